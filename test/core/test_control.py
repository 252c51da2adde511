import math

import numpy as np
import pytest

from lvs_ros.core.control import (BridgeHold, LinearVisualServo, ServoInputs, ServoParams, ServoState,
                                  lvs_control_law, lvs_control_law_image, saturate)
from lvs_ros.core.binocular import image_to_binocular_matrix
from lvs_ros.core.lvs_table import LvsTable

R0 = np.array([[1.0, 0.2, 0.0], [0.0, 2.0, 0.1], [0.3, 0.0, 1.5]])
TABLE = LvsTable(j3=np.array([0.0, 1.0]), R=np.stack([R0, 2 * R0]), C=np.zeros((2, 3)), joints=list("abc"))


def inputs(now, **kw):
    base = dict(V=np.array([0.2, 0.1, 0.9]), V_d=np.array([0.21, 0.08, 0.95]), tip_valid=True,
                target_valid=True, visual_stamp=now, j3=0.5, j3_stamp=now)
    base.update(kw)
    return ServoInputs(**base)


def servo(**kw):
    return LinearVisualServo(TABLE, ServoParams(**{"gain": 4.0, "max_velocity": (10, 10, 10), **kw}))


def test_command_is_minus_lambda_R_of_the_error():
    out = servo().step(10.0, inputs(10.0))
    R = 1.5 * R0   # interpolated at j3 = 0.5
    assert out.state == ServoState.RUNNING
    assert np.allclose(out.command, -4.0 * R @ (np.array([0.2, 0.1, 0.9]) - [0.21, 0.08, 0.95]))
    assert np.allclose(out.command, lvs_control_law(R, [0.2, 0.1, 0.9], [0.21, 0.08, 0.95], 4.0))


def test_image_form_equals_binocular_form():
    f = 300.0
    I, I_d = np.array([3.0, -2.0, 5.0, 4.0]), np.array([1.0, 1.0, 0.0, 2.0])
    T = image_to_binocular_matrix(f)
    assert np.allclose(lvs_control_law_image(R0, T, I, I_d, 2.0), lvs_control_law(R0, T @ I, T @ I_d, 2.0))


def test_saturation_keeps_the_direction():
    u = saturate([4.0, -1.0, 0.5], [1.0, 1.0, 1.0])
    assert np.allclose(u, [1.0, -0.25, 0.125])
    assert np.allclose(saturate([0.1, 0.2, 0.3], [1, 1, 1]), [0.1, 0.2, 0.3])


@pytest.mark.parametrize("kw, state", [
    (dict(tip_valid=False), ServoState.HALTED_FEATURE_LOST),
    (dict(target_valid=False), ServoState.HALTED_FEATURE_LOST),
    (dict(visual_stamp=10.0 - 0.5), ServoState.HALTED_STALE_INPUT),
    (dict(j3_stamp=10.0 - 0.5), ServoState.HALTED_STALE_INPUT),
    (dict(V=np.array([np.nan, 0.1, 0.9])), ServoState.HALTED_NOT_FINITE),
    (dict(V_d=np.array([0.1, np.inf, 0.9])), ServoState.HALTED_NOT_FINITE),
    (dict(j3=float("nan")), ServoState.HALTED_NOT_FINITE),
    (dict(j3=1.5), ServoState.HALTED_LIMIT),
    (dict(V=None), ServoState.WAITING),
    (dict(j3=None), ServoState.WAITING),
])
def test_bad_inputs_halt_with_zero_command(kw, state):
    out = servo().step(10.0, inputs(10.0, **kw))
    assert out.state == state and np.all(out.command == 0.0)
    assert out.detail


def test_resumes_by_itself_when_inputs_are_good_again():
    s = servo()
    assert s.step(10.0, inputs(10.0, tip_valid=False)).state == ServoState.HALTED_FEATURE_LOST
    out = s.step(10.1, inputs(10.1))
    assert out.state == ServoState.RUNNING and np.any(out.command != 0)


def test_converged_after_the_hold_time_and_back_to_running():
    s = servo(converge_threshold=0.01, converge_hold=0.2)
    near = dict(V_d=np.array([0.2, 0.1, 0.905]))
    assert s.step(1.0, inputs(1.0, **near)).state == ServoState.RUNNING
    assert s.step(1.1, inputs(1.1, **near)).state == ServoState.RUNNING
    assert s.step(1.25, inputs(1.25, **near)).state == ServoState.CONVERGED
    assert s.step(1.3, inputs(1.3)).state == ServoState.RUNNING


def test_j3_just_outside_the_table_uses_its_end_further_out_halts():
    out = servo(j3_margin=0.05).step(10.0, inputs(10.0, j3=-0.04))
    assert out.state == ServoState.RUNNING
    assert np.allclose(out.command, lvs_control_law(R0, [0.2, 0.1, 0.9], [0.21, 0.08, 0.95], 4.0))
    assert servo(j3_margin=0.05).step(10.0, inputs(10.0, j3=-0.06)).state == ServoState.HALTED_LIMIT


def test_states_mirror_the_message_constants():
    from lvs_interfaces.msg import ServoStatus
    for state in ServoState:
        assert getattr(ServoStatus, state.name) == int(state)


def test_bridge_hold_reasons_mirror_the_message_constants():
    from lvs_interfaces.msg import BridgeHold as BridgeHoldMsg
    names = {n for n in dir(BridgeHoldMsg) if n.isupper() and isinstance(getattr(BridgeHoldMsg, n), int)}
    assert names == {r.name for r in BridgeHold}
    for reason in BridgeHold:
        assert getattr(BridgeHoldMsg, reason.name) == int(reason)


# ---------- saturate() and the parameters' ranges ----------

@pytest.mark.parametrize("limit", [0.0, -1.0, -0.5, math.nan, math.inf, -math.inf])
def test_saturate_refuses_a_bad_limit_naming_it(limit):
    with pytest.raises(ValueError, match="max_velocity"):
        saturate([0.5, 0.5, 0.5], [1.0, limit, 1.0])
    with pytest.raises(ValueError, match="max_velocity"):
        saturate([0.0, 0.0, 0.0], limit)


@pytest.mark.parametrize("limit", [[], [[1.0, 1.0]], "fast", None, [1.0, "x", 1.0]])
def test_saturate_refuses_limits_that_are_not_numbers(limit):
    with pytest.raises(ValueError, match="max_velocity"):
        saturate([0.5, 0.5], limit)


@pytest.mark.parametrize("limits", [[1.0, 1.0, 1.0], [1e-9, 1e-9, 1e-9], [3.0, 0.5, 2.0], 0.7])
def test_a_zero_command_stays_zero_and_finite(limits):
    u = saturate([0.0, 0.0, 0.0], limits)
    assert np.all(u == 0.0) and np.all(np.isfinite(u))


def test_saturate_per_joint_limits_and_scalar_limit():
    u = saturate([3.0, 0.5, 1.0], [3.0, 0.25, 2.0])       # j1 is 2x over: everything halves
    assert np.allclose(u, [1.5, 0.25, 0.5])
    assert np.allclose(saturate([-4.0, 2.0, 0.0], 2.0), [-2.0, 1.0, 0.0])
    u = saturate([1.0, -1.0, 0.5], [1.0, 1.0, 1.0])        # exactly at the limit: untouched
    assert np.array_equal(u, [1.0, -1.0, 0.5])


def test_saturate_never_exceeds_the_limits_and_keeps_the_direction():
    rng = np.random.default_rng(3)
    for _ in range(2000):
        limits = rng.uniform(1e-3, 5.0, 3)
        u = rng.normal(0.0, 1.0, 3) * rng.choice([1e-6, 1.0, 1e3, 1e12])
        out = saturate(u, limits)
        assert np.all(np.abs(out) <= limits * (1 + 1e-12))
        assert np.allclose(np.cross(out, u), 0.0, atol=1e-9 * max(1.0, np.linalg.norm(u)))
        assert np.all(np.sign(out) == np.sign(u))


@pytest.mark.parametrize("u", [[math.nan, 0.0, 0.0], [math.inf, 0.1, 0.1], [0.1, -math.inf, 0.1]])
def test_saturate_of_a_non_finite_command_holds_still(u):
    out = saturate(u, [1.0, 1.0, 1.0])
    assert np.array_equal(out, np.zeros(3))


def test_saturate_does_not_alias_its_input():
    u = np.array([0.1, 0.2, 0.3])
    out = saturate(u, [1.0, 1.0, 1.0])
    out[0] = 9.0
    assert u[0] == 0.1


@pytest.mark.parametrize("kw, word", [
    (dict(max_velocity=(1.0, 0.0, 1.0)), "max_velocity"),
    (dict(max_velocity=(1.0, -1.0, 1.0)), "max_velocity"),
    (dict(max_velocity=(1.0, math.nan, 1.0)), "max_velocity"),
    (dict(max_velocity=(1.0, 1.0)), "max_velocity"),
    (dict(max_velocity=(1.0, 1.0, 1.0, 1.0)), "max_velocity"),
    (dict(gain=-4.0), "gain"),
    (dict(gain=0.0), "gain"),
    (dict(gain=math.nan), "gain"),
    (dict(gain=math.inf), "gain"),
    (dict(gain="4"), "gain"),
    (dict(stale_frames=-1.0), "stale_frames"),
    (dict(stale_frames=0.5), "stale_frames"),
    (dict(gain_at_zero=1.0, gain_at_infinity=2.0), "gain_at_zero"),
    (dict(converge_threshold=-1.0), "converge_threshold"),
    (dict(converge_hold=-0.1), "converge_hold"),
    (dict(j3_margin=-0.01), "j3_margin"),
    (dict(j3_margin=math.nan), "j3_margin"),
])
def test_out_of_range_servo_params_are_refused_at_construction(kw, word):
    with pytest.raises(ValueError, match=word):
        ServoParams(**kw)


def test_default_and_integer_servo_params_are_accepted():
    ServoParams()
    p = ServoParams(gain=4, max_velocity=[2, 2, 2], converge_hold=0, j3_margin=0)
    assert p.gain == 4


# ---------- the cheaper step: the same numbers as the general path ----------
def test_saturate_of_three_joints_is_the_array_computation_bit_for_bit():
    """The three-float path (limits as a number, list or tuple) against the array path
    (limits as an ndarray, not remembered): identical results, NaN/Inf included."""
    rng = np.random.default_rng(2)
    us = list(rng.normal(scale=2.0, size=(200, 3))) + [np.array([np.nan, 0.1, 0.2]),
                                                       np.array([0.1, np.inf, 0.0]), np.zeros(3)]
    for limits in ((1.0, 0.5, 2.0), [1.0, 0.5, 2.0], 0.7, (0.7,)):
        for u in us:
            fast = saturate(u, limits)
            general = saturate(u, np.array(limits, dtype=float))
            assert fast.dtype == general.dtype and np.array_equal(fast, general, equal_nan=True)
            assert fast is not u


def test_a_bad_limit_is_refused_every_time_not_only_the_first():
    for _ in range(2):
        with pytest.raises(ValueError, match="max_velocity"):
            saturate([0.5, 0.5, 0.5], (1.0, 0.0, 1.0))
    assert np.array_equal(saturate([2.0, 0.0, 0.0], (1.0, 1.0, 1.0)), [1.0, 0.0, 0.0])


def test_servo_sees_a_new_table_and_a_new_j3():
    """The remembered R(j3) follows j3 and an assigned table."""
    s = servo()
    first = s.step(10.0, inputs(10.0, j3=0.5)).command
    assert np.allclose(first, -4.0 * (1.5 * R0) @ (np.array([0.2, 0.1, 0.9]) - [0.21, 0.08, 0.95]))
    assert np.allclose(s.step(10.0, inputs(10.0, j3=1.0)).command, 2.0 / 1.5 * first)
    s.table = LvsTable(j3=TABLE.j3, R=-TABLE.R, C=TABLE.C, joints=TABLE.joints)
    assert np.allclose(s.step(10.0, inputs(10.0, j3=1.0)).command, -2.0 / 1.5 * first)
    assert np.allclose(s.step(10.0, inputs(10.0, j3=0.5)).command, -first)


def test_eq_2_is_eq_1_plus_the_image_term_bit_for_bit():
    """binocular_from_image sums element by element what eq. 1's vector plus the image term's
    vector give: the same floats, small-angle and exact forms."""
    from lvs_ros.core.binocular import binocular_from_camera_angles, binocular_from_image
    rng = np.random.default_rng(9)
    for _ in range(100):
        a = rng.normal(scale=0.3, size=3)
        XL, XR, YL, YR = rng.normal(scale=150.0, size=4)
        for exact, t in ((False, lambda x, f: x / f), (True, np.arctan2)):
            xl, xr, yl, yr = t(XL, 500.0), t(XR, 500.0), t(YL, 510.0), t(YR, 510.0)
            vectors = binocular_from_camera_angles(*a) + np.array([xl - xr, (xl + xr) / 2.0, -(yl + yr) / 2.0])
            assert np.array_equal(binocular_from_image(a, XL, XR, YL, YR, f=500.0, exact=exact, f_y=510.0), vectors)


# ---------- j3 under control ----------
from lvs_ros.core.control import j3_feed_forward, j3_task_velocity, lvs_j3_command  # noqa: E402

C_TABLE = LvsTable(j3=np.array([0.0, 1.0]), R=np.stack([R0, 2 * R0]),
                   C=np.array([[0.0, 0.0, 0.0], [0.1, -0.2, 0.3]]), joints=list("abc"))


def test_j3_task_is_first_order_and_rate_limited():
    assert j3_task_velocity(0.0, 1.0, 4.0, 0.5) == 0.5
    assert j3_task_velocity(1.0, 0.0, 4.0, 0.5) == -0.5
    assert math.isclose(j3_task_velocity(0.95, 1.0, 4.0, 0.5), 0.2)
    assert j3_task_velocity(1.0, 1.0, 4.0, 0.5) == 0.0


def test_feed_forward_is_the_derivative_of_j_prime_times_the_j3_rate():
    V = np.array([0.2, 0.1, 0.9])
    dR, dC = C_TABLE.derivative(0.5)
    ff = j3_feed_forward(dR, dC, V, 0.3)
    h = 1e-6
    (Rp, Cp), (Rm, Cm) = C_TABLE.interpolate(0.5 + h), C_TABLE.interpolate(0.5 - h)
    fd = ((Rp @ V + Cp) - (Rm @ V + Cm)) / (2 * h) * 0.3
    assert np.allclose(ff, fd, atol=1e-8)


def test_j3_servo_commands_j3_and_adds_the_feed_forward():
    s = LinearVisualServo(C_TABLE, ServoParams(gain=4.0, max_velocity=(10, 10, 10), j3_control=True,
                                               j3_goal=1.0, j3_max_velocity=0.5))
    out = s.step(10.0, inputs(10.0))
    assert out.state == ServoState.RUNNING and out.j3_command == 0.5
    V, V_d = np.array([0.2, 0.1, 0.9]), np.array([0.21, 0.08, 0.95])
    plain = lvs_control_law(1.5 * R0, V, V_d, 4.0)
    assert np.allclose(out.command, plain + (R0 @ V + [0.1, -0.2, 0.3]) * 0.5)
    s.params = ServoParams(gain=4.0, max_velocity=(10, 10, 10), j3_control=True, j3_goal=1.0,
                           j3_max_velocity=0.5, feed_forward=False)
    assert np.allclose(s.step(10.1, inputs(10.1)).command, plain)


def test_j3_off_is_the_plain_law_and_halts_stop_j3():
    s = servo(j3_goal=1.0)
    out = s.step(10.0, inputs(10.0))
    assert out.j3_command == 0.0
    assert np.allclose(out.command, lvs_control_law(1.5 * R0, [0.2, 0.1, 0.9], [0.21, 0.08, 0.95], 4.0))
    s = servo(j3_control=True, j3_goal=1.0)
    assert s.step(10.0, inputs(10.0, tip_valid=False)).j3_command == 0.0


def test_j3_goal_is_clipped_to_the_table_and_saturation_scales_j3_alike():
    s = servo(j3_control=True, j3_goal=3.0)
    assert s.j3_goal == 1.0 and s.set_j3_goal(-1.0) == 0.0
    with pytest.raises(ValueError):
        s.set_j3_goal(float("nan"))
    p = ServoParams(j3_control=True, j3_max_velocity=0.5, max_velocity=(0.01, 0.01, 0.01))
    u, w = lvs_j3_command(C_TABLE, [0.2, 0.1, 0.9], [0.21, 0.08, 0.95], 0.5, 1.0, 4.0, p)
    free, w_free = lvs_j3_command(C_TABLE, [0.2, 0.1, 0.9], [0.21, 0.08, 0.95], 0.5, 1.0, 4.0,
                                  ServoParams(j3_control=True, j3_max_velocity=0.5, max_velocity=(9, 9, 9)))
    assert np.max(np.abs(u)) <= 0.01 + 1e-12 and w_free == 0.5
    assert np.allclose(u / np.max(np.abs(u)), free / np.max(np.abs(free))) and math.isclose(w / w_free, u[0] / free[0])


@pytest.mark.parametrize("name, value", [("j3_max_velocity", 0.0), ("j3_max_velocity", float("nan")),
                                         ("j3_goal", float("inf"))])
def test_bad_j3_params_are_refused(name, value):
    with pytest.raises(ValueError, match=name):
        ServoParams(**{name: value})


def _run(servo_, n, V_of_k, V_d=(0.21, 0.08, 0.95)):
    out = None
    for k in range(n):
        t = 10.0 + k / 30.0
        out = servo_.step(t, inputs(t, V=np.array(V_of_k(k)), V_d=np.array(V_d)))
        if out.state.halted:
            return k, out
    return n, out


def test_an_error_that_does_not_fall_halts_with_a_reason_and_stays_halted_until_a_new_target():
    s = servo(progress_frames=30)
    k, out = _run(s, 200, lambda k: (0.2, 0.1, 0.9))      # the leg does not move: constant error
    assert out.state == ServoState.HALTED_NO_PROGRESS and k == 30
    assert "did not fall in 30 frames" in out.detail and not np.any(out.command)
    t = 20.0
    assert s.step(t, inputs(t)).state == ServoState.HALTED_NO_PROGRESS          # latched
    assert s.step(t + 0.1, inputs(t + 0.1, V_d=np.array([0.3, 0.1, 0.9]))).state == ServoState.RUNNING


def test_a_falling_error_and_a_new_target_mid_run_do_not_halt():
    s = servo(progress_frames=30)
    start, goal = np.array([0.2, 0.1, 0.9]), np.array([0.21, 0.08, 0.95])
    k, out = _run(s, 300, lambda k: goal + (start - goal) * 0.97 ** k, V_d=goal)
    assert k == 300 and not out.state.halted
    # the target jumps: the error grows, then falls again
    k, out = _run(s, 120, lambda k: goal + (start - goal) * 3 * 0.97 ** k, V_d=goal)
    assert not out.state.halted, out.detail


def test_a_saturated_command_that_reverses_halts():
    s = servo(progress_frames=30, max_velocity=(0.1, 0.1, 0.1))
    k, out = _run(s, 30, lambda k: (0.2 + 0.1 * (-1) ** k, 0.1, 0.9))
    assert out.state == ServoState.HALTED_NO_PROGRESS and "reversed 4 times" in out.detail and k == 4


def test_progress_frames_zero_is_no_rule():
    k, out = _run(servo(progress_frames=0), 200, lambda k: (0.2, 0.1, 0.9))
    assert k == 200 and out.state == ServoState.RUNNING


def test_estop_and_conflict_halt_with_their_reason():
    s = servo()
    assert s.step(10.0, inputs(10.0, estop=True)).state == ServoState.HALTED_ESTOP
    out = s.step(10.0, inputs(10.0, conflict="second writer /x on lvs/joint_velocity_command"))
    assert out.state == ServoState.HALTED_COMMAND_CONFLICT and "/x" in out.detail
    assert not np.any(out.command)


def test_a_leg_the_bridge_holds_is_named_and_ends_a_no_progress_latch():
    s = servo(progress_frames=30)
    k, out = _run(s, 100, lambda k: (0.2, 0.1, 0.9))
    assert out.state == ServoState.HALTED_NO_PROGRESS
    out = s.step(20.0, inputs(20.0, bridge_hold=BridgeHold.COMMAND_CONFLICT,
                              bridge_hold_detail="second writer /x on /joint_states"))
    assert out.state == ServoState.HALTED_COMMAND_CONFLICT and "bridge holds the leg: second writer /x" in out.detail
    assert s.step(20.1, inputs(20.1)).state == ServoState.RUNNING     # a new run once it is free
    held = s.step(20.2, inputs(20.2, bridge_hold=BridgeHold.ESTOP,
                               bridge_hold_detail="emergency stop released: call ~/reset"))
    assert held.state == ServoState.HALTED_ESTOP and "~/reset" in held.detail
    disarmed = inputs(20.3, bridge_hold=BridgeHold.DISARMED, bridge_hold_detail="disarmed: call ~/enable")
    assert s.step(20.3, disarmed).state == ServoState.WAITING
    # the detail is words only: a reason the servo does not know holds the leg whatever it says
    unknown = s.step(20.4, inputs(20.4, bridge_hold=7, bridge_hold_detail="emergency stop"))
    assert unknown.state == ServoState.HALTED_COMMAND_CONFLICT and not np.any(unknown.command)
    assert s.step(20.5, inputs(20.5, bridge_hold_detail="disarmed")).state == ServoState.RUNNING


def test_feature_lost_halt_carries_the_trackers_reason():
    out = servo().step(10.0, inputs(10.0, target_valid=False,
                                    target_detail="ambiguous: 2 rings near its last position"))
    assert out.state == ServoState.HALTED_FEATURE_LOST and np.all(out.command == 0.0)
    assert out.detail == "target lost: ambiguous: 2 rings near its last position"
    out = servo().step(10.0, inputs(10.0, tip_valid=False, target_valid=False, tip_detail="no sphere"))
    assert out.detail == "tip lost: no sphere; target not seen in both images"
    assert servo().step(10.0, inputs(10.0, tip_valid=False)).detail == "tip not seen in both images"
    # one reason for both (binocular_space could not compute V): said once
    why = "binocular_space: right CameraInfo rejected: fx = 0"
    out = servo().step(10.0, inputs(10.0, tip_valid=False, target_valid=False, tip_detail=why, target_detail=why))
    assert out.state == ServoState.HALTED_FEATURE_LOST and out.detail == f"tip and target lost: {why}"


# ---------- convergence only on features the tracker is sure of ----------
NEAR = dict(V_d=np.array([0.2, 0.1, 0.905]))       # |V - V_d| = 0.005 rad


def test_a_coarse_target_never_converges_the_servo_keeps_servoing_and_says_why():
    s = servo(converge_threshold=0.01, converge_hold=0.2)
    coarse = dict(NEAR, target_confidence=0.5, target_detail="coarse: ring outline")
    for t in np.arange(1.0, 3.0, 1 / 30):
        out = s.step(t, inputs(t, **coarse))
        assert out.state == ServoState.RUNNING
        assert out.detail == "not converged: target confidence 0.50 (below 1): coarse: ring outline"
        np.testing.assert_array_equal(out.command, servo().step(t, inputs(t, **NEAR)).command)
    # sure again: the hold starts then, not from the coarse frames
    assert s.step(3.0, inputs(3.0, **NEAR)).state == ServoState.RUNNING
    assert s.step(3.1, inputs(3.1, **NEAR)).detail == ""
    assert s.step(3.2, inputs(3.2, **NEAR)).state == ServoState.CONVERGED


def test_an_unsure_feature_mid_hold_restarts_it_and_names_both_features():
    s = servo(converge_threshold=0.01, converge_hold=0.2)
    assert s.step(1.0, inputs(1.0, **NEAR)).state == ServoState.RUNNING
    out = s.step(1.1, inputs(1.1, **NEAR, tip_confidence=0.25, target_confidence=0.5,
                             tip_detail="a rival nearby"))
    assert out.detail == ("not converged: tip confidence 0.25 (below 1): a rival nearby; "
                          "target confidence 0.50 (below 1)")
    assert s.step(1.25, inputs(1.25, **NEAR)).state == ServoState.RUNNING   # 0.2 s not since 1.1
    assert s.step(1.45, inputs(1.45, **NEAR)).state == ServoState.CONVERGED


def test_far_from_the_target_an_unsure_feature_is_plain_running():
    out = servo(converge_threshold=0.01).step(1.0, inputs(1.0, target_confidence=0.5))
    assert out.state == ServoState.RUNNING and out.detail == ""


@pytest.mark.parametrize("minimum, confidence, converged", [
    (1.0, 1.0, True), (1.0, 0.999, False), (0.5, 0.5, True), (0.5, 0.49, False), (0.0, 0.0, True),
    (0.0, math.nan, False)])     # NaN is never sure (the node refuses it before: ros.validation)
def test_min_converge_confidence_is_the_line(minimum, confidence, converged):
    s = servo(converge_threshold=0.01, converge_hold=0.0, min_converge_confidence=minimum)
    out = s.step(1.0, inputs(1.0, **NEAR, target_confidence=confidence))
    assert (out.state == ServoState.CONVERGED) == converged


@pytest.mark.parametrize("value", [-0.1, 1.5, math.nan, math.inf])
def test_min_converge_confidence_outside_0_1_is_refused(value):
    with pytest.raises(ValueError, match="min_converge_confidence"):
        ServoParams(min_converge_confidence=value)
