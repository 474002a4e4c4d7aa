"""RobotModel and IK through Python: builtin Pandas against a modified-DH model written here,
the Jacobian against finite differences, IK round trips, and errors mapped to fc exceptions."""

import math

import numpy as np
import pytest

import freecover_cpp as fc

READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


def dh_flange(q, d1=0.333, d3=0.316, a4=0.0825, a5=-0.0825, d5=0.384, a7=0.088):
    """Modified DH (Craig): RotX(alpha) TransX(a) RotZ(theta) TransZ(d), J1..J7 then the flange."""
    rows = [(0, d1, 0), (0, 0, -math.pi / 2), (0, d3, math.pi / 2), (a4, 0, math.pi / 2),
            (a5, d5, -math.pi / 2), (0, 0, math.pi / 2), (a7, 0, math.pi / 2), (0, 0.107, 0)]
    t = np.eye(4)
    for (a, d, alpha), theta in zip(rows, list(q) + [0.0]):
        ca, sa, ct, st = math.cos(alpha), math.sin(alpha), math.cos(theta), math.sin(theta)
        t = t @ np.array([[ct, -st, 0, a],
                          [st * ca, ct * ca, -sa, -d * sa],
                          [st * sa, ct * sa, ca, d * ca],
                          [0, 0, 0, 1]])
    return t


def random_q(robot, rng, margin=0.0):
    limits = robot.limits
    return rng.uniform(limits.lower + margin, limits.upper - margin)


def rotation_angle(a, b):
    return math.acos(np.clip((np.trace(a.T @ b) - 1) / 2, -1.0, 1.0))


def test_builtin_panda_description():
    robot = fc.RobotModel.builtin("panda")
    assert fc.RobotModel.builtin_names() == ["panda", "panda_paper"]
    assert (robot.name, robot.base_link, robot.tip_link, robot.dof) == ("panda", "panda_link0", "panda_link8", 7)
    assert robot.joint_names == [f"panda_joint{i}" for i in range(1, 8)]
    assert repr(robot) == "RobotModel(name='panda', base_link='panda_link0', tip_link='panda_link8', dof=7)"
    limits = robot.limits
    np.testing.assert_allclose(limits.upper[3], -0.0698)
    np.testing.assert_allclose(limits.velocity, [2.175] * 4 + [2.61] * 3)
    np.testing.assert_allclose(limits.acceleration, [15, 7.5, 10, 12.5, 15, 20, 20])
    np.testing.assert_allclose(limits.jerk, [7500, 3750, 5000, 6250, 7500, 10000, 10000])


def test_panda_flange_at_zero():
    t = fc.RobotModel.builtin("panda").fk(np.zeros(7))
    assert t.shape == (4, 4)
    np.testing.assert_allclose(t[:3, 3], [0.088, 0, 0.926], atol=1e-12)
    np.testing.assert_allclose(t[:3, 2], [0, 0, -1], atol=1e-12)


@pytest.mark.parametrize("name, lengths", [("panda", {}),
                                           ("panda_paper", dict(d1=0.3, d3=0.3, a4=0.08, a5=-0.08, d5=0.3, a7=0.08))])
def test_fk_matches_modified_dh(name, lengths):
    robot = fc.RobotModel.builtin(name)
    rng = np.random.default_rng(1)
    for _ in range(100):
        q = random_q(robot, rng)
        np.testing.assert_allclose(robot.fk(q), dh_flange(q, **lengths), atol=1e-9)
        frames = robot.joint_frames(q)
        assert len(frames) == 8
        np.testing.assert_allclose(frames[-1], robot.fk(q), atol=1e-15)


def test_jacobian_matches_finite_differences():
    robot = fc.RobotModel.builtin("panda")
    rng = np.random.default_rng(2)
    h = 1e-6
    for _ in range(20):
        q = random_q(robot, rng)
        jac = robot.jacobian(q)
        assert jac.shape == (6, 7)
        for i in range(7):
            dq = np.zeros(7)
            dq[i] = h
            plus, minus = robot.fk(q + dq), robot.fk(q - dq)
            np.testing.assert_allclose(jac[:3, i], (plus[:3, 3] - minus[:3, 3]) / (2 * h), atol=1e-6)
            skew = (plus[:3, :3] - minus[:3, :3]) / (2 * h) @ robot.fk(q)[:3, :3].T  # dR/dq R^T = [w]x
            np.testing.assert_allclose(jac[3:, i], [skew[2, 1], skew[0, 2], skew[1, 0]], atol=1e-6)


NOZZLE = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.1], [0, 0, 0, 1.0]])


@pytest.mark.parametrize("mode, cone_angle", [("full", 0.0), ("free_tool_z", 0.0), ("tool_z_cone", 0.1)])
def test_ik_round_trip_near_the_seed(mode, cone_angle):
    robot = fc.RobotModel.builtin("panda")
    rng = np.random.default_rng(3)
    for _ in range(20):
        q_true = random_q(robot, rng, margin=0.2)
        target = robot.fk(q_true) @ NOZZLE
        seed = q_true + rng.uniform(-0.05, 0.05, 7)
        result = robot.ik(target, seed, mode=mode, cone_angle=cone_angle, tool=NOZZLE)
        assert result.success, result.reason
        assert robot.within_limits(result.q)
        reached = robot.fk(result.q) @ NOZZLE
        assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) < 1e-7
        z_angle = math.acos(np.clip(reached[:3, 2] @ target[:3, 2], -1, 1))
        if mode == "full":
            assert rotation_angle(reached[:3, :3], target[:3, :3]) < 1e-6
        else:
            assert z_angle < cone_angle + 1e-6
        # q_true solves the task too: the answer, the solution nearest the seed, is no farther.
        assert np.linalg.norm(result.q - seed) <= np.linalg.norm(q_true - seed) + 1e-4


def test_ik_failure_is_a_result():
    robot = fc.RobotModel.builtin("panda")
    target = np.eye(4)
    target[:3, 3] = [2.0, 0.0, 0.5]  # out of reach
    result = robot.ik(target, READY)
    assert not result.success
    assert "mm" in result.reason
    assert result.position_error > 1.0
    assert robot.within_limits(result.q)
    assert "success=False" in repr(result)


def test_limits_can_be_replaced():
    robot = fc.RobotModel.builtin("panda")
    limits = robot.limits
    limits.acceleration = np.full(7, 5.0)
    robot.limits = limits
    np.testing.assert_allclose(robot.limits.acceleration, 5.0)
    limits.jerk = np.ones(6)
    with pytest.raises(fc.InvalidInputError, match="jerk"):
        robot.limits = limits


MIXED_URDF = """<robot name="mixed">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="tool"/>
  <joint name="slide" type="prismatic"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="0.5" velocity="0.2" effort="1"/></joint>
  <joint name="spin" type="continuous"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0.2 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit effort="1" velocity="1.5"/></joint>
  <joint name="flange" type="fixed"><parent link="l2"/><child link="tool"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/></joint>
</robot>"""


def test_user_urdf_from_string_and_file(tmp_path):
    robot = fc.RobotModel.from_urdf_string(MIXED_URDF, "base", "tool")
    assert robot.joint_names == ["slide", "spin"]
    assert robot.limits.upper[1] == math.inf  # continuous
    # URDF has no acceleration or jerk: the documented defaults, never inf, and a warning.
    assert robot.limits.acceleration[0] == pytest.approx(fc.DEFAULT_ACCELERATION_PER_VELOCITY * 0.2)
    assert robot.limits.jerk[1] == pytest.approx(fc.DEFAULT_JERK_PER_ACCELERATION * fc.DEFAULT_ACCELERATION_PER_VELOCITY * 1.5)
    assert robot.default_acceleration == [True, True] and len(robot.limit_warnings) == 2
    # By hand: slide 0.25 along x, then the 0.3 m flange swung 0.5 rad about y.
    np.testing.assert_allclose(robot.fk([0.25, 0.5])[:3, 3],
                               [0.25 + 0.3 * math.sin(0.5), 0.2, 0.1 + 0.3 * math.cos(0.5)], atol=1e-12)
    path = tmp_path / "mixed.urdf"
    path.write_text(MIXED_URDF)
    assert fc.RobotModel.from_urdf(path, "base", "tool").dof == 2
    assert fc.RobotModel.from_urdf(str(path), "l1", "tool").joint_names == ["spin"]


def test_robot_model_errors():
    with pytest.raises(fc.RobotModelError, match="'ur5'"):
        fc.RobotModel.builtin("ur5")
    with pytest.raises(fc.RobotModelError, match="'gripper'"):
        fc.RobotModel.from_urdf_string(MIXED_URDF, "base", "gripper")
    with pytest.raises(fc.RobotModelError, match="no chain"):
        fc.RobotModel.from_urdf_string(MIXED_URDF, "tool", "base")
    with pytest.raises(fc.RobotModelError, match="invalid"):
        fc.RobotModel.from_urdf_string("<robot name='x'>", "a", "b")
    with pytest.raises(fc.RobotModelError, match="missing.urdf"):
        fc.RobotModel.from_urdf("/nonexistent/missing.urdf", "a", "b")
    assert issubclass(fc.RobotModelError, fc.Error)


def test_bad_input_errors():
    robot = fc.RobotModel.builtin("panda")
    with pytest.raises(fc.InvalidInputError, match="7 entries"):
        robot.fk(np.zeros(6))
    with pytest.raises(fc.InvalidInputError, match="1-dimensional"):
        robot.jacobian(np.zeros((7, 1)))
    with pytest.raises(fc.InvalidInputError, match="non-finite"):
        robot.fk([0, 0, math.nan, 0, 0, 0, 0])
    with pytest.raises(fc.InvalidInputError, match="array of numbers"):
        robot.fk(["a"] * 7)
    with pytest.raises(fc.InvalidInputError, match="target must be a 4x4"):
        robot.ik(np.eye(3), READY)
    with pytest.raises(fc.InvalidInputError, match="seed"):
        robot.ik(np.eye(4), READY[:6])
    with pytest.raises(fc.InvalidInputError, match="mode"):
        robot.ik(robot.fk(READY), READY, mode="sideways")
    with pytest.raises(fc.InvalidInputError, match="tool"):
        robot.ik(robot.fk(READY), READY, tool=np.full((4, 4), math.inf))
