"""The timing stage through the planner: the spray spot held at task.speed on the passes, alpha and
the standoff on every timed sample, and the spray flags; on the bundled jobs and on surfaces made
here. The spot is measured independently of the planner: rays from the sampled TCPs cast with trimesh."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import trimesh

import freecover_cpp as fc
from freecover_cpp.examples import EXAMPLES

JOB = """\
mesh:
  file: part.obj
  units: m
  pose: {{xyz: {xyz}, rpy_deg: {rpy}}}
surface:
  type: {kind}
  frame: {{xyz: {frame_xyz}, rpy_deg: {frame_rpy}}}
task:
  offset: 0.1
  max_angle_deg: 10
  cell: [0.01, 0.01]
  pattern: {{kind: raster, spacing: 0.03}}
  speed: {speed}
"""


def sheet(width: float, height: float, depth, step: float, jitter: float, seed: int):
    """A vertical sheet in the mesh's yz-plane, x = depth(y, z), over y in [-width/2, width/2] and z in
    [0, height]; interior vertices jittered in y and z by up to `jitter` (m) so the triangles differ."""
    rng = np.random.default_rng(seed)
    ys, zs = np.linspace(-width / 2, width / 2, round(width / step) + 1), np.linspace(0, height, round(height / step) + 1)
    y, z = np.meshgrid(ys, zs, indexing="ij")
    inner = (np.abs(y) < width / 2 - 1e-9) & (z > 1e-9) & (z < height - 1e-9)
    y = y + inner * rng.uniform(-jitter, jitter, y.shape)
    z = z + inner * rng.uniform(-jitter, jitter, z.shape)
    vertices = np.column_stack([depth(y.ravel(), z.ravel()), y.ravel(), z.ravel()])
    n = len(zs)
    faces = [(i * n + j, (i + 1) * n + j, (i + 1) * n + j + 1) for i in range(len(ys) - 1) for j in range(n - 1)]
    faces += [(i * n + j, (i + 1) * n + j + 1, i * n + j + 1) for i in range(len(ys) - 1) for j in range(n - 1)]
    return vertices, np.array(faces)


def cylinder_front(radius: float, height: float, span_deg: float, step: float):
    """The part of a vertical cylinder around the mesh's z axis that faces -x, span_deg wide."""
    phis = np.radians(np.linspace(180 - span_deg / 2, 180 + span_deg / 2, round(radius * math.radians(span_deg) / step) + 1))
    zs = np.linspace(0, height, round(height / step) + 1)
    p, z = np.meshgrid(phis, zs, indexing="ij")
    vertices = np.column_stack([radius * np.cos(p.ravel()), radius * np.sin(p.ravel()), z.ravel()])
    n = len(zs)
    faces = [(i * n + j, (i + 1) * n + j, (i + 1) * n + j + 1) for i in range(len(phis) - 1) for j in range(n - 1)]
    faces += [(i * n + j, (i + 1) * n + j + 1, i * n + j + 1) for i in range(len(phis) - 1) for j in range(n - 1)]
    return vertices, np.array(faces), 180 - span_deg / 2


def surfaces():
    plate = sheet(0.30, 0.20, lambda y, z: 0 * y, 0.02, 0.004, seed=3)
    wave = sheet(0.28, 0.18, lambda y, z: 0.015 * np.sin(2 * np.pi * y / 0.28), 0.01, 0.002, seed=5)
    cylinder, cyl_faces, phi0 = cylinder_front(0.25, 0.18, 60, 0.01)
    return {
        "plate": (plate, dict(xyz=[0.5, 0.05, 0.25], rpy=[0, 0, 10], kind="SoT", frame_xyz=[0, -0.15, 0], frame_rpy=[0, 0, 0])),
        "wave": (wave, dict(xyz=[0.48, 0.0, 0.3], rpy=[0, 0, 0], kind="SoT", frame_xyz=[0, -0.14, 0], frame_rpy=[0, 0, 0])),
        "cylinder": ((cylinder, cyl_faces),
                     dict(xyz=[0.75, 0.0, 0.25], rpy=[0, 0, 0], kind="SoR", frame_xyz=[0, 0, 0], frame_rpy=[0, 0, phi0])),
    }


def plan_job(job_path: Path):
    job = fc.load_job(job_path)
    mesh = fc.load_mesh(job.mesh.file, units=job.mesh.units)
    config = job.to_config(mesh)
    return job, mesh, config, fc.Planner(config).plan(mesh)


def measured_spot(job, mesh, config, r):
    """Per sample: spot (NaN where the ray misses), tilt (rad), distance TCP to spot (m)."""
    pose = job.mesh.pose.matrix()
    world = trimesh.Trimesh(np.asarray(mesh.vertices) @ pose[:3, :3].T + pose[:3, 3], np.asarray(mesh.faces), process=False)
    tcp = np.array([config.robot.fk(q) @ np.asarray(config.tool) for q in np.asarray(r.traj_q)])
    origins, axes = tcp[:, :3, 3], tcp[:, :3, 2]
    locations, rays, faces = world.ray.intersects_location(origins, axes, multiple_hits=False)
    spot = np.full((len(tcp), 3), np.nan)
    tilt = np.full(len(tcp), np.nan)
    spot[rays] = locations
    normals = r.normal_sign * world.face_normals[faces]
    tilt[rays] = np.arccos(np.clip(np.einsum("ij,ij->i", axes[rays], -normals), -1, 1))
    distance = np.linalg.norm(spot - origins, axis=1)
    return spot, tilt, distance


def check_timed_samples(job, mesh, config, r):
    """What must hold on every timed sample of a feasible plan, measured here."""
    spot, tilt, distance = measured_spot(job, mesh, config, r)
    assert np.isfinite(spot).all(), "the tool axis misses the part"
    assert tilt.max() <= math.radians(job.task.max_angle_deg) + 1e-6
    assert np.abs(distance - job.task.offset).max() <= 0.01  # the band is a few mm (derived tolerance)
    np.testing.assert_allclose(np.asarray(r.traj_psi), tilt, atol=1e-6)
    np.testing.assert_allclose(np.asarray(r.traj_spot), spot, atol=1e-6)
    # The spray flag follows the pattern: a sample sprays only between two spraying waypoints.
    spray, wp_spray = np.asarray(r.traj_spray), np.asarray(r.wp_spray)
    k = np.clip(np.searchsorted(np.asarray(r.waypoint_time), np.asarray(r.traj_time), side="right") - 1, 0, len(wp_spray) - 2)
    assert (spray <= wp_spray[k] * wp_spray[k + 1]).all()
    # The cap holds: on a pass the spot never runs more than 5 % over task.speed.
    t = np.asarray(r.traj_time)
    speed = np.linalg.norm(np.diff(spot, axis=0), axis=1) / np.diff(t)
    on = (spray[1:] == 1) & (spray[:-1] == 1)
    assert speed[on].max() <= 1.05 * job.task.speed
    # The planner's own figure agrees with the one measured here.
    step = np.linalg.norm(np.diff(spot, axis=0), axis=1)
    within = step[on & (np.abs(speed - job.task.speed) <= 0.05 * job.task.speed)].sum() / step[on].sum()
    assert r.metrics["spot_within_5pct_on_pass"] == pytest.approx(within, abs=0.01)
    return within


@pytest.mark.parametrize("name", ["plate", "wave", "cylinder"])
@pytest.mark.parametrize("speed", [0.05, 0.10])
def test_generated_surface_keeps_the_spot_on_speed_and_alpha_on_every_sample(tmp_path, name, speed):
    (vertices, faces), fields = surfaces()[name]
    trimesh.Trimesh(vertices, faces, process=False).export(tmp_path / "part.obj")
    (tmp_path / "job.yaml").write_text(JOB.format(speed=speed, **fields))
    job, mesh, config, r = plan_job(tmp_path / "job.yaml")
    assert r.feasible, r.reason
    within = check_timed_samples(job, mesh, config, r)
    assert within >= 0.95, r.slowdowns


@pytest.mark.parametrize("example", EXAMPLES, ids=lambda e: e.name)
def test_bundled_job_holds_alpha_and_the_standoff_on_every_sample(example):
    job, mesh, config, r = plan_job(example.job(1))
    if not r.feasible and r.failed_stage == "path" and r.reason.startswith("timed trajectory"):
        # The planner caught a sample outside alpha or the standoff: it must say when and where.
        assert "at t = " in r.reason and "(waypoints " in r.reason
        return
    assert r.feasible, r.reason
    check_timed_samples(job, mesh, config, r)
    assert r.metrics["max_psi_samples_deg"] <= job.task.max_angle_deg + 1e-6
