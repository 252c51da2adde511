import itertools
import math

import numpy as np
import pytest

from lvs_ros.core.joint_guard import (DEFAULT_DECELERATION, DEFAULT_MARGIN, CommandGuard, JointLimits,
                                      braking_speed, check_guard_params, limit_velocity, safe_velocity)
from lvs_ros.core.kinematics import LEG_JOINTS, REDUNDANT_JOINT
from lvs_ros.core.urdf_model import load_robot, urdf_path

DT = 1.0 / 240.0   # the bridge's physics step (physics_rate_hz 240)


@pytest.fixture(scope="module")
def limits():
    return JointLimits.from_robot(load_robot("hoap1"), LEG_JOINTS)


def test_limits_cut_only_the_motion_past_a_limit():
    lower, upper = np.array([-1.0, -1.0]), np.array([1.0, 1.0])
    u = limit_velocity([0.99, 0.0], [2.0, 2.0], lower, upper, dt=0.01)
    assert np.allclose(u, [1.0, 2.0])            # 0.01 rad of room in one step of 0.01 s
    assert np.allclose(limit_velocity([1.0, -1.0], [1.0, -1.0], lower, upper, 0.01), [0.0, 0.0])
    assert np.allclose(limit_velocity([1.2, -1.2], [-0.5, 0.5], lower, upper, 0.01), [-0.5, 0.5])


def test_limits_come_from_the_urdf(limits):
    robot = load_robot("hoap1")
    for k, name in enumerate(LEG_JOINTS):
        j = robot.joint(name)
        assert (limits.lower[k], limits.upper[k], limits.velocity[k]) == (j.lower, j.upper, j.velocity)
    assert limits.names == LEG_JOINTS


@pytest.mark.parametrize("lower, upper, velocity, word", [
    ([-1.0], [1.0], [0.0], "velocity limit"),
    ([-1.0], [1.0], [-3.0], "velocity limit"),
    ([-1.0], [1.0], [math.inf], "velocity limit"),      # a URDF <limit> without velocity
    ([-1.0], [1.0], [math.nan], "velocity limit"),
    ([1.0], [-1.0], [3.0], "position limits"),
    ([1.0], [1.0], [3.0], "position limits"),
    ([-math.inf], [1.0], [3.0], "position limits"),
    ([math.nan], [1.0], [3.0], "position limits"),
    ([-1.0, -1.0], [1.0], [3.0], "shape"),
])
def test_bad_limits_are_configuration_errors_naming_the_joint(lower, upper, velocity, word):
    with pytest.raises(ValueError, match=word):
        JointLimits(("jx",), lower, upper, velocity)


def test_a_urdf_without_velocity_limits_is_refused(tmp_path):
    text = urdf_path("hoap1").read_text().replace('velocity="3.0"', "", 1)
    path = tmp_path / "novel.urdf"
    path.write_text(text)
    from lvs_ros.core.urdf_model import RobotModel
    with pytest.raises(ValueError, match="j0_hip_yaw"):
        JointLimits.from_robot(RobotModel.from_file(path), LEG_JOINTS)


@pytest.mark.parametrize("dt, margin, decel, word", [
    (0.0, 0.02, 20.0, "dt"), (-DT, 0.02, 20.0, "dt"), (math.nan, 0.02, 20.0, "dt"), (math.inf, 0.02, 20.0, "dt"),
    (DT, -0.01, 20.0, "margin"), (DT, math.nan, 20.0, "margin"), (DT, 1.5, 20.0, "margin"),
    (DT, 0.02, 0.0, "deceleration"), (DT, 0.02, -1.0, "deceleration"), (DT, 0.02, math.nan, "deceleration"),
])
def test_bad_guard_parameters_raise(limits, dt, margin, decel, word):
    with pytest.raises(ValueError, match=word):
        check_guard_params(limits, dt, margin, decel)
    with pytest.raises(ValueError, match=word):
        safe_velocity([0.0, 0.6, 1.4], [0.0, 0.0, 0.0], limits, dt, margin, decel)


def test_speed_is_scaled_uniformly_to_the_urdf_limit(limits):
    v = limits.velocity
    u = safe_velocity([0.0, 0.6, 1.4], [100.0, -50.0, 10.0], limits, DT)
    assert np.max(np.abs(u) / v) == pytest.approx(1.0)
    assert u / np.linalg.norm(u) == pytest.approx(np.array([100.0, -50.0, 10.0]) / np.linalg.norm([100, -50, 10]))
    small = 0.5 * v * np.array([1.0, -1.0, 0.3])
    assert np.array_equal(safe_velocity([0.0, 0.6, 1.4], small, limits, DT), small)


@pytest.mark.parametrize("q, u", [
    ([0.0, 0.6, 1.4], [math.nan, 0.0, 0.0]),
    ([0.0, 0.6, 1.4], [math.inf, 0.0, 0.0]),
    ([0.0, 0.6, 1.4], [0.0, -math.inf, 0.0]),
    ([math.nan, 0.6, 1.4], [1.0, 1.0, 1.0]),
    ([0.0, math.inf, 1.4], [1.0, 1.0, 1.0]),
])
def test_non_finite_commands_or_positions_hold_still(limits, q, u):
    assert np.array_equal(safe_velocity(q, u, limits, DT), np.zeros(3))


def test_wrong_lengths_raise(limits):
    with pytest.raises(ValueError, match="3 joints"):
        safe_velocity([0.0, 0.6], [0.0, 0.0, 0.0], limits, DT)
    with pytest.raises(ValueError, match="3 joints"):
        safe_velocity([0.0, 0.6, 1.4], [0.0, 0.0], limits, DT)


def test_within_the_margin_no_velocity_toward_the_limit(limits):
    lo, hi, m = limits.lower, limits.upper, DEFAULT_MARGIN
    at_upper = hi - m / 2
    u = safe_velocity(at_upper, limits.velocity, limits, DT)
    assert np.all(u == 0.0)
    away = safe_velocity(at_upper, -0.5 * limits.velocity, limits, DT)
    assert np.allclose(away, -0.5 * limits.velocity)          # moving back inside is not cut
    at_lower = lo + m / 2
    assert np.all(safe_velocity(at_lower, -limits.velocity, limits, DT) == 0.0)
    beyond = lo - 0.05                                         # past a limit (e.g. started there)
    assert np.all(safe_velocity(beyond, -limits.velocity, limits, DT) == 0.0)
    assert np.allclose(safe_velocity(beyond, 0.3 * limits.velocity, limits, DT), 0.3 * limits.velocity)


def test_braking_speed_stops_within_the_room():
    a, dt = 20.0, DT
    for room in (0.0, 1e-5, 1e-4, 3e-4, 1e-3, 0.004, 0.01, 0.0333, 0.1, 1.0):
        v = float(braking_speed(room, dt, a))
        assert v * dt <= room + 1e-15
        # the distance of this step and of braking at a from the next one, step by step
        travelled, speed = 0.0, v
        while speed > 0:
            travelled += speed * dt
            speed -= a * dt
        assert travelled <= room + 1e-12
    assert float(braking_speed(0.01, dt)) == pytest.approx(0.01 / dt)    # no deceleration: the step only
    assert float(braking_speed(-0.5, dt, a)) == 0.0


def integrate(limits, q0, command, seconds=3.0, dt=DT, **kw):
    """The bridge's loop on an ideal velocity motor: u = guard(q, command), q += u dt."""
    q = np.array(q0, dtype=float)
    worst_past, worst_speed, trace = -np.inf, 0.0, []
    for _ in range(int(round(seconds / dt))):
        u = safe_velocity(q, command, limits, dt, **kw)
        worst_speed = max(worst_speed, float(np.max(np.abs(u) / limits.velocity)))
        q = q + u * dt
        worst_past = max(worst_past, float(np.max(np.maximum(limits.lower - q, q - limits.upper))))
        trace.append(q.copy())
    return q, worst_past, worst_speed, np.array(trace)


COMMANDS = [c for c in itertools.product((-100.0, -50.0, 0.0, 50.0, 100.0), repeat=3) if any(c)]


@pytest.mark.parametrize("command", COMMANDS)
def test_huge_commands_never_pass_a_limit_nor_the_velocity_limit(limits, command):
    _, past, speed, _ = integrate(limits, [0.0, 0.6, 1.4], command)
    assert past <= -DEFAULT_MARGIN + 1e-12, f"{past} rad past a limit"
    assert speed <= 1.0 + 1e-12, f"{speed} x the URDF velocity limit"


@pytest.mark.parametrize("dt", [1.0 / 1000, 1.0 / 240, 1.0 / 100, 1.0 / 30])
@pytest.mark.parametrize("margin, decel", [(0.0, math.inf), (0.0, 20.0), (0.05, math.inf), (0.02, 5.0)])
def test_any_step_and_margin_stop_at_the_margin(limits, dt, margin, decel):
    for command in ([-100.0] * 3, [100.0] * 3, [-50.0, 50.0, -50.0]):
        q, past, speed, _ = integrate(limits, [0.0, 0.6, 1.4], command, seconds=3.0, dt=dt,
                                      margin=margin, deceleration=decel)
        assert past <= -margin + 1e-12 and speed <= 1.0 + 1e-12
        # and it gets there: the joint ends at the margin's edge, not short of it
        edge = np.where(np.sign(command) > 0, limits.upper - margin, limits.lower + margin)
        assert q == pytest.approx(edge, abs=1e-6)


def test_random_states_and_commands_keep_the_invariants(limits):
    rng = np.random.default_rng(11)
    lo, hi = limits.lower, limits.upper
    for _ in range(3000):
        q = rng.uniform(lo - 0.1, hi + 0.1)
        u = rng.normal(0.0, 30.0, 3) * rng.choice([0.01, 1.0, 100.0])
        dt = rng.choice([1e-3, DT, 0.01, 0.05])
        out = safe_velocity(q, u, limits, dt)
        assert np.all(np.abs(out) <= limits.velocity * (1 + 1e-12))
        nxt = q + out * dt
        inside = (q >= lo + DEFAULT_MARGIN) & (q <= hi - DEFAULT_MARGIN)
        assert np.all(nxt[inside] >= lo[inside] + DEFAULT_MARGIN - 1e-12)
        assert np.all(nxt[inside] <= hi[inside] - DEFAULT_MARGIN + 1e-12)
        # outside the band a joint may only move back toward it, never further out
        assert np.all(out[q > hi - DEFAULT_MARGIN] <= 0.0) and np.all(out[q < lo + DEFAULT_MARGIN] >= 0.0)
        assert np.all(np.sign(out) * np.sign(u) >= 0)             # never reversed


def test_command_timeout_and_bad_commands():
    g = CommandGuard(3, timeout=0.1)
    assert np.all(g.velocity(0.0) == 0)
    assert g.set(1.0, [0.1, 0.2, 0.3])
    assert np.allclose(g.velocity(1.05), [0.1, 0.2, 0.3])
    assert np.all(g.velocity(1.11) == 0) and g.timed_out(1.11)
    assert not g.set(1.2, [np.nan, 0, 0]) and np.all(g.velocity(1.2) == 0)
    assert not g.set(1.2, [0, 0]) and g.rejected == 2


@pytest.mark.parametrize("bad", [
    [math.nan, 0, 0], [0, math.inf, 0], [0, 0, -math.inf], [0, 0], [0, 0, 0, 0], [], [[0, 0, 0]],
    "abc", None, [object(), 0, 0], ["1", "x", "2"],
])
def test_a_bad_command_replaces_the_good_one_with_stillness(bad):
    g = CommandGuard(3, timeout=0.1)
    assert g.set(1.0, [0.5, 0.5, 0.5])
    assert not g.set(1.01, bad)
    assert np.all(g.velocity(1.02) == 0) and g.rejected == 1 and g.last_error


def test_clock_going_back_times_the_command_out():
    g = CommandGuard(3, timeout=0.1)
    assert g.set(100.0, [0.5, 0.5, 0.5])
    assert np.all(g.velocity(0.01) == 0)             # sim clock reset: not a command of the future
    assert not g.set(math.nan, [0.1, 0.1, 0.1]) and np.all(g.velocity(100.0) == 0)


@pytest.mark.parametrize("n, timeout", [(0, 0.1), (3, 0.0), (3, -1.0), (3, math.nan), (3, math.inf), (2.5, 0.1)])
def test_bad_guard_configuration_raises(n, timeout):
    with pytest.raises(ValueError):
        CommandGuard(n, timeout)


# ---------- the bridge's PyBullet loop (-50 rad/s once drove j0 to -1.252, j1 to -0.65) ----------

def physics_run(command, seconds=1.0, urdf=None, guard=True, frames_massless=True):
    """The bridge's loop; frames_massless as sim.physics does for the URDF's links without an
    <inertial> (PyBullet alone would give each 1 kg and 1 kg m^2)."""
    pytest.importorskip("pybullet")
    from lvs_ros.sim.physics import RobotPhysics
    robot = load_robot("hoap1")
    limits = JointLimits.from_robot(robot, LEG_JOINTS)
    physics = RobotPhysics(str(urdf or urdf_path("hoap1")), DT, LEG_JOINTS, gravity=0.0,
                           massless_links=robot.massless_links if frames_massless else ())
    try:
        physics.reset(dict(zip(list(LEG_JOINTS) + [REDUNDANT_JOINT], [0.0, 0.6, 1.4, 0.0])))
        past, speed = -np.inf, 0.0
        for _ in range(int(round(seconds / DT))):
            q = np.array([physics.positions()[n] for n in LEG_JOINTS])
            u = safe_velocity(q, command, limits, DT) if guard else np.asarray(command, float)
            speed = max(speed, float(np.max(np.abs(u) / limits.velocity)))
            physics.step(u)
            q = np.array([physics.positions()[n] for n in LEG_JOINTS])
            past = max(past, float(np.max(np.maximum(limits.lower - q, q - limits.upper))))
        return past, speed
    finally:
        physics.close()


@pytest.mark.parametrize("value", [-100.0, -50.0, 50.0, 100.0])
def test_pybullet_bridge_loop_stays_inside_the_limits(value):
    past, speed = physics_run([value] * 3)
    assert past < 0.0 and speed <= 1.0 + 1e-12
    assert physics_run([value] * 3, seconds=0.5, guard=False)[0] > 0.0 or value > 0  # the case it guards


def test_pybullet_mixed_commands_stay_inside_the_limits():
    for command in ([-100.0, -100.0, 100.0], [100.0, -100.0, 100.0], [-50.0, 50.0, -50.0]):
        past, speed = physics_run(command)
        assert past < -DEFAULT_MARGIN / 2 and speed <= 1.0 + 1e-12


def test_frames_given_pybullets_default_mass_drag_a_joint_past_its_limit():
    """Why sim.physics makes the URDF's frame links massless: with PyBullet's 1 kg and
    1 kg m^2 on the tip marker and the optical frames, braking j0/j1 drags j2 past 2.4 rad."""
    past, _ = physics_run([-100.0, -100.0, 100.0], frames_massless=False)
    assert past > 0.0


def test_pybullet_mixed_commands_with_the_frame_links_given_an_inertia(tmp_path):
    inertial = ('<inertial><mass value="0.001"/><inertia ixx="1e-7" iyy="1e-7" izz="1e-7" ixy="0" '
                'ixz="0" iyz="0"/></inertial>')
    text = urdf_path("hoap1").read_text().replace('<link name="tip_marker">', '<link name="tip_marker">' + inertial)
    for side in ("left", "right"):
        text = text.replace(f'<link name="{side}_camera_optical_frame"/>',
                            f'<link name="{side}_camera_optical_frame">{inertial}</link>')
    path = tmp_path / "hoap1_inertial.urdf"
    path.write_text(text)
    for command in ([-100.0, -100.0, 100.0], [100.0, -100.0, 100.0], [-50.0, 50.0, -50.0]):
        past, speed = physics_run(command, urdf=path)
        assert past < -DEFAULT_MARGIN / 2 and speed <= 1.0 + 1e-12


def test_defaults_are_sane():
    assert 0 < DEFAULT_MARGIN < 0.1 and DEFAULT_DECELERATION > 0


def _array_braking_speed(room, dt, deceleration):
    """The braking speed as the array code computed it before the guard worked on floats
    (the reference the one formula, joint_guard._braking_speed, must equal)."""
    room = np.maximum(np.asarray(room, dtype=float), 0.0)
    step = room / dt
    if math.isinf(deceleration):
        return step
    a = float(deceleration)
    return np.minimum(step, -a * dt + np.sqrt((a * dt) ** 2 + 2 * a * room))


def _array_limit_velocity(q, u, lower, upper, dt, margin, deceleration):
    q, u = np.asarray(q, float), np.asarray(u, float)
    up = _array_braking_speed(np.asarray(upper, float) - margin - q, dt, deceleration)
    down = _array_braking_speed(q - (np.asarray(lower, float) + margin), dt, deceleration)
    return np.clip(u, -down, up)


def test_float_path_gives_the_array_code_numbers():
    """safe_velocity and limit_velocity (the bridge's and the in-process model's guard) work
    on Python floats; their numbers are those of the array code they replaced (saturate, then
    the clip to the braking speeds), bit for bit: random positions inside, near and beyond the
    limits, commands under and over the velocity limits, finite and infinite deceleration,
    zero and non-zero margins."""
    from lvs_ros.core.control import saturate
    rng = np.random.default_rng(7)
    for n in (1, 3, 4):
        lower = rng.uniform(-2.0, 0.0, n)
        limits = JointLimits(tuple(f"j{k}" for k in range(n)), lower, lower + rng.uniform(0.5, 3.0, n),
                             rng.uniform(0.5, 6.0, n))
        for _ in range(3000):
            span = limits.upper - limits.lower
            q = limits.lower + span * rng.uniform(-0.2, 1.2, n)
            u = rng.normal(0.0, 4.0, n) * (rng.uniform() < 0.9)
            dt = float(rng.choice([1 / 240, 1 / 100, 0.05]))
            margin = float(rng.choice([0.0, 0.02, 0.1]))
            decel = float(rng.choice([math.inf, 20.0, 3.0]))
            reference = _array_limit_velocity(q, saturate(u, limits.velocity), limits.lower, limits.upper,
                                              dt, margin, decel)
            assert np.array_equal(safe_velocity(q, u, limits, dt, margin, decel), reference)
            assert np.array_equal(limit_velocity(q, u, limits.lower, limits.upper, dt, margin, decel),
                                  _array_limit_velocity(q, u, limits.lower, limits.upper, dt, margin, decel))


def test_limit_velocity_does_not_pass_a_command_for_an_unknown_position():
    """A joint whose position or command is not finite gets NaN from limit_velocity (the
    model's guard: the failure shows), never its command unclipped; the others are cut as
    usual."""
    u = limit_velocity([math.nan, 0.99, 0.0], [2.0, 2.0, math.inf], [-1.0] * 3, [1.0] * 3, dt=0.01)
    assert math.isnan(u[0]) and u[1] == pytest.approx(1.0) and math.isnan(u[2])
