"""experiments.plotting: the one matplotlib set-up (Agg, files only) and figure save."""
import subprocess
import sys

from lvs_ros.experiments import plotting


def test_pyplot_is_on_agg_and_save_writes_closes_and_makes_the_folder(tmp_path):
    plt = plotting.pyplot()
    assert plt.get_backend().lower() == "agg"
    fig, ax = plt.subplots()
    ax.plot([0, 1], [1, 0])
    path = plotting.save(fig, tmp_path / "new" / "folder" / "x.png", dpi=50)
    assert path == tmp_path / "new" / "folder" / "x.png"
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not plt.fignum_exists(fig.number)


def test_importing_the_plotting_modules_does_not_import_matplotlib():
    code = ("import sys; import lvs_ros.experiments.plotting, lvs_ros.experiments.fitting, lvs_ros.bench.report; "
            "print('matplotlib.pyplot' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
