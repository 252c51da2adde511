"""lvs_ros.sim.physics.RobotPhysics.drive: a joint switched between velocity-driven and held
(the bridge's j3: driven while its command is not zero, held where it stopped otherwise)."""
import pytest

from lvs_ros.core.kinematics import LEG_JOINTS, REDUNDANT_JOINT
from lvs_ros.core.urdf_model import load_robot, urdf_path

DT = 1.0 / 240.0


@pytest.fixture
def physics():
    pytest.importorskip("pybullet")
    from lvs_ros.sim.physics import RobotPhysics
    robot = load_robot("hoap1")
    ph = RobotPhysics(str(urdf_path("hoap1")), DT, LEG_JOINTS, gravity=0.0, massless_links=robot.massless_links)
    ph.reset(dict(zip([*LEG_JOINTS, REDUNDANT_JOINT], [0.0, 0.6, 1.4, 0.2])))
    yield ph
    ph.close()


def test_a_driven_joint_follows_its_velocity_and_is_held_where_it_stopped(physics):
    j3 = REDUNDANT_JOINT
    assert j3 not in physics.velocity_joints and physics.held[j3] == 0.2
    physics.drive(j3, velocity_driven=True)
    assert physics.velocity_joints == [*LEG_JOINTS, j3] and j3 not in physics.held
    physics.drive(j3, velocity_driven=True)               # no change
    assert physics.velocity_joints == [*LEG_JOINTS, j3]
    for _ in range(48):                                   # 0.2 s at 0.5 rad/s, the leg still
        physics.step([0.0, 0.0, 0.0, 0.5])
    moved = physics.positions()[j3]
    assert moved == pytest.approx(0.3, abs=0.01)
    physics.drive(j3, velocity_driven=False)
    assert physics.velocity_joints == list(LEG_JOINTS) and physics.held[j3] == moved
    for _ in range(48):                                   # held: a velocity for j3 is not taken
        physics.step([0.0, 0.0, 0.0])
    assert physics.positions()[j3] == pytest.approx(moved, abs=1e-3)
    physics.drive(j3, velocity_driven=False)              # no change
    assert physics.held[j3] == moved
