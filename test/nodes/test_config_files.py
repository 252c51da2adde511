"""Every node parameter file in config/ against its node's schema (lvs_ros.nodes.schemas):
only declared names, values the node accepts at start-up, every key documented by a comment."""
import pathlib

import pytest

from lvs_ros.nodes.parameters import check_yaml
from lvs_ros.nodes.schemas import SCHEMAS

CONFIG = pathlib.Path(__file__).resolve().parents[2] / "config"
NOT_NODE_FILES = ("sim_graph.yaml",)          # the graph; *_lvs_table.yaml: R(j3) tables
FILES = sorted(p for p in CONFIG.glob("*.yaml")
               if p.name not in NOT_NODE_FILES and not p.name.endswith("_lvs_table.yaml"))


def test_every_node_has_a_config_file_and_every_file_a_node():
    assert sorted(p.stem for p in FILES) == sorted(SCHEMAS)


@pytest.mark.parametrize("path", FILES, ids=[p.name for p in FILES])
def test_config_file_matches_its_node_schema(path):
    problems = check_yaml(path, SCHEMAS[path.stem])
    assert problems == [], "\n".join(problems)


@pytest.mark.parametrize("path", FILES, ids=[p.name for p in FILES])
def test_config_file_sets_every_declared_parameter(path):
    """The file is where a graph's values are read: a parameter missing from it runs with a
    default nobody sees in config/."""
    import yaml
    schema = SCHEMAS[path.stem]
    given = yaml.safe_load(path.read_text())[schema.node]["ros__parameters"]

    def names(d, prefix=""):
        for k, v in d.items():
            yield from names(v, f"{prefix}{k}.") if isinstance(v, dict) else [prefix + k]
    assert sorted(set(schema.names) - set(names(given))) == []
