"""`lvs explore` through the lockstep graph: a short exploration's bag pairs every pose once and
`lvs fit --from-bag` fits it (the fit's accuracy is test/cli/test_fit_from_bag.py's, on the
committed bag)."""
import numpy as np

from lvs_ros.cli import explore as explore_cli
from lvs_ros.cli import fit as fit_cli
from lvs_ros.experiments import fitting
from lvs_ros.core.lvs_table import load_table


def test_explore_records_pairs_that_fit_a_table(tmp_path):
    bag = tmp_path / "bag"
    assert explore_cli.main(["--out", str(bag), "--points", "10", "--j3", "0", "30", "--seed", "3",
                             "--log-dir", str(tmp_path / "logs")]) == 0
    binocular, joints = fitting.read_bag_samples(bag)
    V, q, counts = fitting.pair_samples(binocular, joints)
    # the 20 sampled poses each once, at the two j3 values; the bridge's start pose counts too
    # when the recorder saw enough of its frames before the first reset (a wall-clock matter)
    assert counts["pairs"] in (20, 21) and counts["tip_invalid"] == 0
    assert len(np.unique(np.round(q, 4), axis=0)) == counts["pairs"]
    assert sorted(set(np.round(np.degrees(q[:, 3]), 6))) == [0.0, 30.0]
    out = tmp_path / "table.yaml"
    assert fit_cli.main(["--from-bag", str(bag), "--out", str(out)]) == 0
    table = load_table(out, bag_sha256=fitting.bag_sha256(bag))
    assert np.allclose(np.degrees(table.j3), [0.0, 30.0], atol=1e-6)
