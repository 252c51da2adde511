import copy

import numpy as np
import pytest
import yaml

from lvs_ros.core.lvs_table import LvsTable, TableError, load_table, save_table


@pytest.fixture
def table_doc(tmp_path):
    t = LvsTable(j3=np.array([0.0, 0.5, 1.0]), R=np.stack([np.eye(3) * (1 + k) for k in range(3)]),
                 C=np.array([[0.0, 0.1, 0.2]] * 3), joints=["a", "b", "c"], urdf_sha256="abc", robot="x")
    path = tmp_path / "t.yaml"
    save_table(path, t)
    return path, yaml.safe_load(path.read_text())


def write(tmp_path, doc, text=None):
    p = tmp_path / "bad.yaml"
    p.write_text(text if text is not None else yaml.safe_dump(doc))
    return p


def test_round_trip_and_interpolation(table_doc):
    path, _ = table_doc
    t = load_table(path, urdf_sha256="abc")
    R, C = t.interpolate(0.25)
    assert np.allclose(R, np.eye(3) * 1.5) and np.allclose(C, [0.0, 0.1, 0.2])
    assert np.allclose(t.interpolate(1.0)[0], np.eye(3) * 3)


def test_interpolation_outside_the_grid_raises(table_doc):
    t = load_table(table_doc[0])
    for bad in (-0.1, 1.1, float("nan")):
        with pytest.raises(TableError, match="outside the table's range"):
            t.interpolate(bad)


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d.pop("R"), "missing field 'R'"),
    (lambda d: d.__setitem__("R", [[[1, 2], [3, 4]]] * 3), "field 'R' has shape"),
    (lambda d: d.__setitem__("C", [[0, 0, "x"]] * 3), "field 'C' is not a numeric array"),
    (lambda d: d["C"][1].__setitem__(0, float("nan")), "field 'C' holds a non-finite number"),
    (lambda d: d.__setitem__("j3", [0.0, 1.0, 0.5]), "field 'j3' must be strictly increasing"),
    (lambda d: d.__setitem__("j3", []), "field 'j3' must be a non-empty list"),
    (lambda d: d["units"].__setitem__("angles", "deg"), "field 'units'"),
    (lambda d: d.__setitem__("format_version", 99), "field 'format_version'"),
    (lambda d: d.__setitem__("joints", ["a"]), "field 'joints'"),
    (lambda d: d.__setitem__("V_order", ["theta", "gamma", "delta"]), "field 'V_order'"),
])
def test_malformed_tables_are_rejected_naming_field_and_file(tmp_path, table_doc, mutate, message):
    doc = copy.deepcopy(table_doc[1])
    mutate(doc)
    path = write(tmp_path, doc)
    with pytest.raises(TableError) as exc:
        load_table(path)
    assert message in str(exc.value) and str(path) in str(exc.value)


def test_urdf_hash_mismatch_is_rejected(table_doc):
    with pytest.raises(TableError, match="urdf_sha256.*fitted on another robot"):
        load_table(table_doc[0], urdf_sha256="def")


def test_unreadable_and_non_yaml_files(tmp_path):
    with pytest.raises(TableError, match="cannot read"):
        load_table(tmp_path / "missing.yaml")
    with pytest.raises(TableError, match="not valid YAML"):
        load_table(write(tmp_path, None, text="R: [1, 2\n"))
    with pytest.raises(TableError, match="mapping at the top level"):
        load_table(write(tmp_path, None, text="- 1\n- 2\n"))


def test_the_shipped_tables_are_plausible_and_r_times_1000_is_not():
    from lvs_ros.core.kinematics import LegEyeModel
    from lvs_ros.core.lvs_table import PLAUSIBLE_SPAN, implausible
    from lvs_ros.core.urdf_model import load_robot, share_dir
    model = LegEyeModel(load_robot("hoap1"))
    for name in ("hoap1_lvs_table.yaml", "paper_lvs_table.yaml"):
        t = load_table(share_dir() / "config" / name)
        assert implausible(t, model) == "", name
        big = copy.deepcopy(t)
        big.R = t.R * 1000
        reason = implausible(big, model)
        assert "does not describe this robot" in reason and f"at most {PLAUSIBLE_SPAN:g} x" in reason
        one = copy.deepcopy(t)
        one.R = t.R.copy()
        one.R[-1] *= 1000             # R(j3) at one j3 only, as the reproduction's
        assert implausible(one, model)
