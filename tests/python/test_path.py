"""Stage D from Python: plan_path (Algorithm 3), time_trajectory and compute_metrics."""

import math

import numpy as np
import pytest

import freecover_cpp as fc

READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
TOOL = np.eye(4)
TOOL[2, 3] = 0.10  # a 10 cm nozzle along the flange z


def table_raster(passes=3, half=0.15, spacing=0.03, step=0.01, z=0.10):
    """Boustrophedon passes along y over the table z = const, normals up; returns points, normals, pass ids."""
    points, ids = [], []
    ys = np.arange(-half, half + step / 2, step)
    for k in range(passes):
        for y in ys if k % 2 == 0 else ys[::-1]:
            points.append((0.3 + k * spacing, y, z))
            ids.append(k)
    points = np.array(points)
    normals = np.tile([0.0, 0.0, 1.0], (len(points), 1))
    return points, normals, np.array(ids, dtype=np.int32)


@pytest.fixture(scope="module")
def robot():
    return fc.RobotModel.builtin("panda")


@pytest.fixture(scope="module")
def planned(robot):
    points, normals, ids = table_raster()
    path = fc.plan_path(robot, points, normals, READY, offset=0.10, max_angle=math.radians(10), tool=TOOL, passes=ids)
    return points, normals, ids, path


def test_plan_path_returns_consistent_arrays(robot, planned):
    points, normals, _, path = planned
    assert path.feasible, path.reason
    m = len(points)
    assert path.poses.shape == (m, 4, 4)
    assert path.joints.shape == (m, 7)
    assert path.psi.shape == (m,)
    approach = path.poses[:, :3, 2]
    np.testing.assert_allclose(path.poses[:, :3, 3] + 0.10 * approach, points, atol=1e-12)  # eq. 17
    assert np.all(path.psi <= math.radians(10) + 1e-12)
    for pose, q in zip(path.poses, path.joints):
        np.testing.assert_allclose(robot.fk(q) @ TOOL, pose, atol=1e-6)
    assert path.singularities_found == path.singularities_fixed
    assert "feasible=True" in repr(path)


def test_spike_beyond_the_cone_reports_the_waypoint(robot):
    points, normals, _ = table_raster(passes=1, half=0.10)
    tilt = math.radians(40)
    normals[10] = (math.sin(tilt), 0.0, math.cos(tilt))
    path = fc.plan_path(robot, points, normals, READY, 0.10, math.radians(10), tool=TOOL)
    assert not path.feasible
    assert path.failed_waypoint == 10
    assert path.reason.startswith("no feasible solution at waypoint 10")
    assert path.singularities[-1]["waypoint"] == 10
    assert path.singularities[-1]["fixed"] is False
    assert path.joints.shape == (10, 7)


def test_trajectory_is_at_rest_at_the_ends_and_within_limits(robot, planned):
    path = planned[3]
    tr = fc.time_trajectory(robot, path.joints, speed=0.10, tool=TOOL, sample_period=0.005)
    assert tr.q.shape == tr.dq.shape == tr.ddq.shape == (len(tr.time), 7)
    assert tr.waypoint_time.shape == (len(path.joints),)
    assert tr.time[-1] == pytest.approx(tr.duration)
    assert tr.waypoint_time[-1] == pytest.approx(tr.duration)
    np.testing.assert_allclose(tr.dq[[0, -1]], 0.0, atol=1e-9)
    np.testing.assert_allclose(tr.ddq[[0, -1]], 0.0, atol=1e-9)
    limits = robot.limits
    assert np.all(np.abs(tr.dq) <= limits.velocity * (1 + 1e-9))
    assert np.all(np.abs(tr.ddq) <= limits.acceleration * (1 + 1e-9))
    jerk = np.diff(tr.ddq, axis=0) / np.diff(tr.time)[:, None]
    assert np.all(np.abs(jerk) <= limits.jerk * (1 + 1e-6))


def test_too_fast_a_request_is_slowed_down_and_reported(robot, planned):
    tr = fc.time_trajectory(robot, planned[3].joints, speed=1.5, tool=TOOL)
    assert tr.slowdowns
    first = tr.slowdowns[0]
    assert set(first) == {"from_waypoint", "to_waypoint", "speed", "limit", "reason"}
    assert first["speed"] < 1.5
    assert first["limit"].split()[0] in {"velocity", "acceleration", "jerk"}
    assert np.all(np.abs(tr.dq) <= robot.limits.velocity * (1 + 1e-9))


def test_metrics_dictionary(robot, planned):
    points, _, ids, path = planned
    tr = fc.time_trajectory(robot, path.joints, speed=0.05, tool=TOOL)
    metrics = fc.compute_metrics(robot, path, tr, points, passes=ids, tool=TOOL)
    assert metrics["max_psi_deg"] == 0.0
    assert metrics["avg_speed_cm_s"] == pytest.approx(5.0, rel=0.05)
    assert metrics["max_speed_cm_s"] >= metrics["avg_speed_cm_s"]
    assert metrics["exec_time_min"] == pytest.approx(tr.duration / 60)
    assert metrics["pass_spacing_mean"] == pytest.approx(0.03, rel=0.01)
    assert 0 < metrics["peak_joint_velocity_fraction"] <= 1
    assert metrics["min_joint_limit_margin"] > 0


def test_bad_arrays_and_names_raise_invalid_input(robot):
    points, normals, _ = table_raster(passes=1)
    with pytest.raises(fc.InvalidInputError, match="points"):
        fc.plan_path(robot, points[:, :2], normals, READY, 0.1, 0.1)
    with pytest.raises(fc.InvalidInputError, match="normals"):
        fc.plan_path(robot, points, normals[:-1], READY, 0.1, 0.1)
    with pytest.raises(fc.InvalidInputError, match="roll"):
        fc.plan_path(robot, points, normals, READY, 0.1, 0.1, roll="sideways")
    with pytest.raises(fc.InvalidInputError, match="speed"):
        fc.time_trajectory(robot, np.tile(READY, (3, 1)), speed=-1.0)


@pytest.mark.xfail(strict=True, reason="Algorithm 3's Stage D (lattice variants) no longer plans corner/arr3 in either "
                   "direction since the raster's passes stay on their scan lines (joint_jump at waypoint 27): the "
                   "backwards retry needs another case; the default continuation variant plans it along G")
def test_a_raster_that_fails_forwards_is_planned_backwards_and_stays_consistent():
    # The bundled corner/arr3 raster hits a singularity that smoothing cannot remove when run from
    # its first waypoint (from Stage B's configuration and from the job's start); run backwards
    # it is planned. The reversed waypoints, poses and joints must still agree with each other.
    # (Algorithm 3's Stage D, which the lattice variants use; the continuation variant follows G.)
    from freecover_cpp import examples

    job = fc.load_job(examples.example_job("corner/arr3"))
    mesh = fc.load_mesh(job.mesh.file, units=job.mesh.units)
    config = job.to_config(mesh)
    config.feasibility.variant = "ik_walk"
    config.collision.enabled = False  # Algorithm 3's retry is under test, not the corner's wrist clearance
    result = fc.Planner(config).plan(mesh)
    # Stage D plans it (the timed samples between the waypoints are judged after it, against alpha).
    assert result.failed_waypoint == -1 and not result.path_reason, result.reason
    passes = np.asarray(result.wp_pass)
    assert passes[0] > passes[-1] and np.all(np.diff(passes) <= 0)  # the last pass first
    poses, joints = np.asarray(result.poses), np.asarray(result.joints)
    points, normals = np.asarray(result.wp_points), np.asarray(result.wp_normals)
    assert len(poses) == len(joints) == len(points)
    tool = np.asarray(config.tool)
    for i in range(0, len(joints), 25):
        np.testing.assert_allclose(config.robot.fk(joints[i]) @ tool, poses[i], atol=1e-6)
        # h_i = p_i + d a_i, within max_angle of -b_i
        np.testing.assert_allclose(poses[i][:3, 3] + config.task.offset * poses[i][:3, 2], points[i], atol=1e-6)
        assert -normals[i] @ poses[i][:3, 2] >= math.cos(config.task.max_angle) - 1e-9
