"""Table provenance: a table fitted on a URDF (urdf_sha256) or from a bag (provenance: bag,
bag_sha256); what load_table accepts and the errors for a mismatch."""
import numpy as np
import pytest
import yaml

from lvs_ros.core.lvs_table import LvsTable, TableError, load_table, save_table

BAG = "b" * 64
URDF = "a" * 64


def table(**kw):
    return LvsTable(j3=np.array([0.0, 0.5]), R=np.stack([np.eye(3)] * 2), C=np.zeros((2, 3)),
                    joints=["a", "b", "c"], robot="x", **kw)


def test_bag_table_round_trips_and_loads_whatever_the_urdf(tmp_path):
    path = tmp_path / "t.yaml"
    save_table(path, table(bag_sha256=BAG))
    doc = yaml.safe_load(path.read_text())
    assert doc["provenance"] == "bag" and doc["bag_sha256"] == BAG and "urdf_sha256" not in doc
    t = load_table(path, urdf_sha256=URDF)   # what lvs_controller does: no URDF to match
    assert t.provenance == "bag" and t.bag_sha256 == BAG and t.urdf_sha256 == ""
    assert load_table(path, bag_sha256=BAG).bag_sha256 == BAG
    with pytest.raises(TableError, match="fitted from another recording"):
        load_table(path, bag_sha256="c" * 64)


def test_urdf_table_is_unchanged_and_not_a_bag_table(tmp_path):
    path = tmp_path / "t.yaml"
    save_table(path, table(urdf_sha256=URDF))
    doc = yaml.safe_load(path.read_text())
    assert "provenance" not in doc and doc["urdf_sha256"] == URDF   # the committed tables' format
    assert load_table(path, urdf_sha256=URDF).provenance == "urdf"
    with pytest.raises(TableError, match="fitted on another robot"):
        load_table(path, urdf_sha256="d" * 64)
    with pytest.raises(TableError, match="not from the bag"):
        load_table(path, bag_sha256=BAG)


@pytest.mark.parametrize("change, message", [
    ({"provenance": "guess"}, "field 'provenance' is 'guess'"),
    ({"provenance": "bag"}, "needs field 'bag_sha256'"),
    ({"provenance": "bag", "bag_sha256": "xyz"}, "needs field 'bag_sha256'"),
    ({"provenance": "bag", "bag_sha256": BAG, "urdf_sha256": URDF}, "not both"),
    ({"bag_sha256": BAG}, "add 'provenance: bag'"),
])
def test_inconsistent_provenance_is_rejected(tmp_path, change, message):
    path = tmp_path / "t.yaml"
    save_table(path, table(urdf_sha256=""))
    doc = yaml.safe_load(path.read_text())
    doc.pop("urdf_sha256")
    doc.update(change)
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(TableError, match=message) as exc:
        load_table(path)
    assert str(path) in str(exc.value)
