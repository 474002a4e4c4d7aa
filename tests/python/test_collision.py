"""Collision keys of job.yaml (collision, cell.obstacles, robot.tool_body, robot.package_dirs), their errors,
and a plan the collision check stops: exit 3, the bodies in report.json's infeasible_regions."""

from __future__ import annotations

import json

import numpy as np
import pytest

import freecover_cpp as fc
from freecover_cpp.job import JobError, load_job

def test_defaults_are_on_with_the_nozzle_body(plate_job):
    job = load_job(plate_job)
    config = job.to_config()
    assert config.collision.enabled and config.collision.self
    assert config.collision.clearance == pytest.approx(0.01)
    body = config.collision.tool_body
    assert body.shape.kind == "cylinder" and body.shape.radius == pytest.approx(0.02)
    assert body.pose[2, 3] == pytest.approx(0.05)  # a 0.10 m cylinder starting at the flange
    assert job.resolved()["collision"] == {"enabled": True, "clearance": 0.01, "self": True, "allowed_pairs": []}


def test_obstacles_tool_body_and_package_dirs_are_read(plate_job, tmp_path):
    (tmp_path / "robots").mkdir()
    (tmp_path / "wall.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    plate_job.write_text(plate_job.read_text() + """
robot:
  package_dirs: [robots]
  tool_body: {mesh: wall.obj, units: mm, pose: {xyz: [0, 0, 0.01]}}
collision: {clearance: 0.02, self: false, allowed_pairs: [[panda_link5, tool]]}
cell:
  obstacles:
    - {name: table, box: [1.2, 0.8, 0.05], pose: {xyz: [0.6, 0.0, -0.025]}}
    - {name: booth_wall, mesh: wall.obj, units: m}
""")
    job = load_job(plate_job)
    c = job.to_config().collision
    assert c.clearance == pytest.approx(0.02) and not c.self
    assert c.allowed_pairs == [("panda_link5", "tool")]
    assert c.package_dirs == [str((tmp_path / "robots").resolve())]
    assert c.tool_body.shape.kind == "mesh" and np.asarray(c.tool_body.shape.vertices).max() == pytest.approx(0.001)
    assert [o.name for o in c.obstacles] == ["table", "booth_wall"]
    assert c.obstacles[0].pose[2, 3] == pytest.approx(-0.025)
    text = job.to_config().to_text()
    assert fc.PlannerConfig.from_text(text).to_text() == text


@pytest.mark.parametrize("extra, where", [
    ("cell:\n  obstacles:\n    - {name: t, box: [1, 1]}\n", "cell.obstacles[0].box: expected 3 numbers"),
    ("cell:\n  obstacles:\n    - {box: [1, 1, 1]}\n", "cell.obstacles[0].name: required key missing"),
    ("cell:\n  obstacles:\n    - {name: a, box: [1, 1, 1], sphere: {radius: 1}}\n", "give exactly one shape"),
    ("cell:\n  obstacles:\n    - {name: a, box: [1, 1, 1]}\n    - {name: a, box: [1, 1, 1]}\n", "used twice"),
    ("collision: {clearance: -0.01}\n", "collision.clearance: must be >= 0 m"),
    ("collision: {enabled: 1}\n", "collision.enabled: expected true or false"),
    ("collision: {allowed_pairs: [[a]]}\n", "collision.allowed_pairs[0]: expected a pair"),
    ("robot:\n  tool_body: {cylinder: {radius: 0.02}}\n", "robot.tool_body.cylinder.length: required key missing"),
    ("robot:\n  package_dirs: [nowhere]\n", "robot.package_dirs[0]: no such folder"),
])
def test_bad_collision_keys_name_file_line_and_key(plate_job, extra, where):
    plate_job.write_text(plate_job.read_text() + extra)
    with pytest.raises(JobError) as error:
        load_job(plate_job)
    message = str(error.value)
    assert where in message and message.startswith(str(plate_job) + ":")
    assert "\n" not in message


def test_an_unknown_allowed_pair_name_is_an_error_of_the_plan(plate_job):
    plate_job.write_text(plate_job.read_text() + "collision: {allowed_pairs: [[panda_link2, nothing]]}\n")
    job = load_job(plate_job)
    with pytest.raises(fc.InvalidInputError, match="no body or link named 'nothing'"):
        fc.Planner(job.to_config()).plan(fc.load_mesh(job.mesh.file, units=job.mesh.units))


def test_a_far_obstacle_gives_the_same_plan():
    from freecover_cpp import examples

    job = load_job(examples.example_job("curvy"))
    mesh = fc.load_mesh(job.mesh.file, units=job.mesh.units)
    config = job.to_config(mesh)
    plain = fc.Planner(config).plan(mesh)
    assert plain.feasible, plain.reason
    collision = config.collision
    far = np.eye(4)
    far[:3, 3] = [-1.5, 1.5, 0.2]
    collision.obstacles = [fc.CollisionBody("far_box", fc.CollisionShape.box(np.array([0.3, 0.3, 0.3])), far)]
    config.collision = collision
    again = fc.Planner(config).plan(mesh)
    assert again.feasible
    assert np.array_equal(np.asarray(again.traj_q), np.asarray(plain.traj_q))
    assert np.array_equal(np.asarray(again.joints), np.asarray(plain.joints))


def test_a_collision_becomes_an_infeasible_region_of_kind_collision():
    from types import SimpleNamespace

    from freecover_cpp import outputs

    hit = {"bodies": ("panda_link4", "table"), "distance": -0.004, "threshold": 0.012, "sample": 41, "time": 0.41,
           "waypoint": 2, "cell": -1}
    result = SimpleNamespace(feasible=False, collision=hit, wp_cell=np.array([5, 6, 7]),
                             cell_jk=np.array([[0, k] for k in range(10)]))
    (region,) = outputs.collision_regions(result)
    assert region == {"cells": [[0, 7]], "kind": "collision",
                      "evidence": {"bodies": ["panda_link4", "table"], "distance": -0.004, "threshold": 0.012,
                                   "waypoint": 2, "time_s": 0.41}}
    assert outputs.collision_regions(SimpleNamespace(feasible=True, collision=None)) == []


def test_the_world_is_queryable_from_python():
    robot = fc.RobotModel.builtin("panda")
    options = fc.CollisionOptions()
    options.self = False
    options.obstacles = [fc.CollisionBody("wall", fc.CollisionShape.box(np.array([0.02, 2.0, 2.0])),
                                          np.array([[1, 0, 0, 0.9], [0, 1, 0, 0], [0, 0, 1, 0.5], [0, 0, 0, 1.0]]))]
    world = fc.CollisionWorld(robot, np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int32), options)
    ready = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    assert not world.check(ready).colliding
    nearest = world.closest(ready)
    assert nearest.body_b == "wall" and nearest.distance > 0.1
    assert world.check(ready, margin=nearest.distance + 1e-3).colliding
    assert "panda_link7#1" in world.body_names
