"""The demo's progress line (tqdm): shown only when asked, from the first frame on, and cleared
when the run ends, so the run's result lines stand alone."""
import io
import types

from lvs_ros.experiments.demo import ProgressBar


def status(err):
    return types.SimpleNamespace(error_norm=err, state_name="RUNNING")


def test_a_disabled_bar_writes_nothing():
    out = io.StringIO()
    bar = ProgressBar("j3 = 30 deg", 4.0, out, enabled=False)
    bar.show(1.0, status(0.01))
    bar.close()
    assert out.getvalue() == ""


def test_the_bar_starts_at_the_first_frame_and_is_cleared_at_close():
    out = io.StringIO()
    bar = ProgressBar("j3 = 30 deg", 4.0, out, enabled=True)
    assert out.getvalue() == ""                 # nothing before the first frame
    bar.show(0.0, None)
    assert "j3 = 30 deg: t =  0.00 of 4.0 s" in out.getvalue()
    for k in range(1, 200):                     # past the run's length: held at its end
        bar.show(k / 30, status(0.01 / k))
    assert bar.bar.n == 4.0
    bar.close()
    text = out.getvalue()
    assert "\n" not in text and text.endswith("\r")
    assert text.rsplit("\r", 2)[-2].strip() == ""   # the last thing written blanks the line
