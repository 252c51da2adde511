"""sim/lockstep.py: which frame's command the next step needs, missed frames, restarts."""
import pytest

from lvs_ros.sim.lockstep import Lockstep

T = 33_333_333


def test_delay_one_needs_the_answer_to_the_frame_before():
    ls = Lockstep(T, delay_frames=1)
    assert ls.awaited_ns() is None and ls.ready()          # frame 0: nothing to wait for
    assert ls.advance() == T
    assert ls.awaited_ns() == 0 and not ls.ready()          # frame 1 needs frame 0's answer
    assert not ls.answer(-5) and not ls.ready()             # an older stamp answers nothing
    assert ls.answer(0) and ls.ready()
    assert not ls.answer(0)                                 # the same answer twice is not new
    ls.advance()
    assert ls.awaited_ns() == T and not ls.ready()


def test_delay_zero_runs_one_after_the_other_and_missed_frames_are_counted():
    ls = Lockstep(T, delay_frames=0)
    assert ls.awaited_ns() == 0 and not ls.ready()
    ls.advance(missed=True)
    assert ls.missed == 1 and ls.stamp_ns() == T
    ls.answer(T)
    assert ls.ready()


def test_restart_moves_time_forward_and_old_answers_do_not_count():
    ls = Lockstep(T, delay_frames=1)
    for _ in range(5):
        ls.answer(ls.stamp_ns())
        ls.advance()
    before = ls.stamp_ns()
    start = ls.restart()
    assert start == before + T and ls.stamp_ns() == start and ls.frame == 0
    ls.answer(before)                                        # in flight from the old run
    ls.advance()
    assert not ls.ready()                                    # needs the new frame 0's answer
    ls.answer(start)
    assert ls.ready()


@pytest.mark.parametrize("period, delay", [(0, 1), (-1, 1), (T, -1)])
def test_bad_settings_are_refused(period, delay):
    with pytest.raises(ValueError):
        Lockstep(period, delay_frames=delay)


def test_jitter_draws_a_delay_between_d_and_d_plus_j_that_repeats():
    from lvs_ros.sim.lockstep import Lockstep
    T = 33_333_333
    a = Lockstep(period_ns=T, delay_frames=1, jitter_frames=2, jitter_seed=5)
    b = Lockstep(period_ns=T, delay_frames=1, jitter_frames=2, jitter_seed=5)
    delays = [a.effect_frame(a.stamp_ns(k)) - k for k in range(300)]
    assert set(delays) == {1, 2, 3}                       # d .. d + J, each drawn
    assert delays == [b.effect_frame(b.stamp_ns(k)) - k for k in range(300)]   # a run repeats
    other = Lockstep(period_ns=T, delay_frames=1, jitter_frames=2, jitter_seed=6)
    assert delays != [other.effect_frame(other.stamp_ns(k)) - k for k in range(300)]
    plain = Lockstep(period_ns=T, delay_frames=1)
    assert all(plain.effect_frame(plain.stamp_ns(k)) == k + 1 for k in range(50))
    with pytest.raises(ValueError):
        Lockstep(period_ns=T, jitter_frames=-1)


def test_more_sources_each_step_waits_for_every_answer():
    """Active gaze: the step waits for the camera command too, whichever comes first."""
    ls = Lockstep(T, delay_frames=1, sources=("gaze",))
    ls.advance()
    assert ls.answer(0) and not ls.ready()                   # the joint command alone is not enough
    assert ls.answer_from("gaze", 0) and ls.ready()
    assert not ls.answer_from("gaze", 0)                     # not new
    ls.advance()
    assert ls.answer_from("gaze", T) and not ls.ready()      # now the other way round
    assert ls.answer(T) and ls.ready()
    with pytest.raises(KeyError):
        ls.answer_from("elsewhere", T)
    assert Lockstep(T, sources=()).newest_from == {}


def test_restart_forgets_an_answer_latched_from_the_future():
    """An answer stamped far ahead (2e9 s) would make every later frame ready: restart() drops it."""
    ls = Lockstep(T, delay_frames=1, sources=("gaze",))
    ls.advance()
    assert ls.answer(2 * 10**18) and ls.answer_from("gaze", 2 * 10**18)
    ls.advance()
    assert ls.ready()                                   # the latch stands for this frame
    start = ls.restart()
    ls.advance()
    assert ls.newest_answer_ns < start and not ls.ready()
    assert ls.answer(start) and not ls.ready()          # the gaze latch went too
    assert ls.answer_from("gaze", start) and ls.ready()
