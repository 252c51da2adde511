"""Every node parameter file in config/ against its node's schema (lvs_ros.ros.schemas):
only declared names, values the node accepts at start-up, every key documented by a comment
and followed by the schema's own `#:` line (type, unit, range); and the per-node parameters of
config/sim_graph.yaml."""
import pathlib

import pytest
import yaml

from lvs_ros.ros.parameters import BUILTIN, ParameterError, check_yaml, stale_schema_lines
from lvs_ros.ros.schemas import SCHEMAS
from lvs_ros.process import flat_params

CONFIG = pathlib.Path(__file__).resolve().parents[2] / "config"
GRAPH = CONFIG / "sim_graph.yaml"
FILES = sorted(p for p in CONFIG.glob("*.yaml")
               if p != GRAPH and not p.name.endswith("_lvs_table.yaml"))   # tables: R(j3)

# Keys of the current files with no comment above them (found by this test). strict: once a
# file is documented the marker must go.
UNDOCUMENTED: dict[str, str] = {}   # file -> keys known to lack a comment (none)


def ids(paths):
    return [p.name for p in paths]


def test_every_node_has_a_config_file_and_every_file_a_node():
    assert sorted(p.stem for p in FILES) == sorted(SCHEMAS)


@pytest.mark.parametrize("path", FILES, ids=ids(FILES))
def test_config_file_holds_only_declared_names_with_valid_values(path):
    problems = check_yaml(path, SCHEMAS[path.stem], comments=False)
    assert problems == [], "\n".join(problems)


@pytest.mark.parametrize("path", [
    pytest.param(p, marks=pytest.mark.xfail(strict=True, reason=f"no comment above: {UNDOCUMENTED[p.name]}"))
    if p.name in UNDOCUMENTED else p for p in FILES], ids=ids(FILES))
def test_config_file_documents_every_key(path):
    problems = check_yaml(path, SCHEMAS[path.stem])
    assert problems == [], "\n".join(problems)


@pytest.mark.parametrize("path", FILES, ids=ids(FILES))
def test_config_file_states_the_schemas_unit_and_range_for_every_key(path):
    """Each key's `#:` comment is what the schema says (one source of types, units and
    ranges): a parameter added or changed in schemas.py fails here until the command in the
    message rewrites the files."""
    problems = stale_schema_lines(path, SCHEMAS[path.stem])
    assert problems == [], "\n".join(problems)


def test_sim_graph_node_parameters_are_declared_and_valid():
    """The graph file's per-node `parameters:`, its `realtime:` and `real_scene:` overrides and its `gaze:` nodes
    and parameters reach the nodes
    as -p overrides (nested mappings flattened to dotted names, as the launchers do): the same
    rules as the nodes' own files."""
    graph = yaml.safe_load(GRAPH.read_text())
    given = [(n["executable"], n.get("parameters") or {}) for n in graph["nodes"]]
    given += list((graph.get("realtime") or {}).items())
    given += list((graph.get("real_scene") or {}).items())
    given += [(n["executable"], n.get("parameters") or {}) for n in graph["gaze"]["nodes"]]
    given += list(graph["gaze"]["parameters"].items())
    assert given
    for exe, params in given:
        schema = SCHEMAS[exe]
        params = flat_params(params)
        ours = {k: v for k, v in params.items() if k not in BUILTIN}
        assert all(isinstance(params[k], bool) for k in params if k in BUILTIN), (exe, params)
        try:
            schema.validate(ours)
        except ParameterError as exc:
            pytest.fail(f"{GRAPH.name}, {exe}: {exc}")


def test_the_rewrite_command_lists_then_mends_an_out_of_date_file(tmp_path, capsys):
    from lvs_ros.ros import config_comments
    for path in FILES:
        (tmp_path / path.name).write_text(path.read_text())
    stale = tmp_path / "lvs_controller.yaml"
    stale.write_text(stale.read_text().replace("#: double, > 0 [1/s], finite", "#: double, >= 7"))
    assert config_comments.main(["--check", str(tmp_path)]) == 1
    assert "lvs_controller.yaml:" in capsys.readouterr().out
    assert config_comments.main([str(tmp_path)]) == 0
    assert config_comments.main(["--check", str(tmp_path)]) == 0
    assert stale.read_text() == (CONFIG / "lvs_controller.yaml").read_text()
