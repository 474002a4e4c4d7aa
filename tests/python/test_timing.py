"""The timing stage: the spray spot held at task.speed on the passes, alpha and the standoff on every
timed sample, and the spray flags; on surfaces made here (plan_path + time_trajectory, the spot
measured on a mesh of the surface) and on the bundled jobs (through the planner). The spot is
measured independently of freecover: rays from the sampled TCPs cast with trimesh."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import trimesh

import freecover_cpp as fc
from freecover_cpp import placement
from freecover_cpp.examples import EXAMPLES
from freecover_cpp.job import Pose, load_job

READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
FACING_WALL = np.array([0.0, 0.0, 0.0, -1.2, 0.0, 2.77, 0.785])  # flange horizontal, along +x
TOOL = np.eye(4)
TOOL[2, 3] = 0.10


def raster(surface, y_half: float, z0: float, spacing: float, passes: int, step: float, overshoot: float = 0.03):
    """A boustrophedon raster in surface parameters (y, z): passes along y over [-y_half, y_half] that
    run `overshoot` further at both ends with the gun off, as painters do, and climbs of `spacing` in
    z between them (spray 0). surface(y, z) -> (point, unit normal toward the tool)."""
    points, normals, spray = [], [], []
    reach = y_half + overshoot
    along, climb = round(2 * reach / step), round(spacing / step)
    for k in range(passes):
        z, end = z0 + k * spacing, (-reach if k % 2 == 0 else reach)
        for c in range(1, climb) if k else []:
            p, n = surface(end, z - spacing + c * step)
            points.append(p), normals.append(n), spray.append(0)
        for s in range(along + 1):
            y = -reach + s * step
            p, n = surface(y if k % 2 == 0 else -y, z)
            points.append(p), normals.append(n), spray.append(int(abs(y) <= y_half + 1e-9))
    return np.array(points), np.array(normals), np.array(spray)


def table(y, z):
    """The plane z = 0.10 in front of the base, normal +z; z maps to world x = 0.3 + z."""
    return np.array([0.3 + z, y, 0.10]), np.array([0.0, 0.0, 1.0])


def cylinder(y, z, x0=0.65, r=0.25):
    """The vertical cylinder of radius r around (x0 + r, 0, z), the side facing the base."""
    normal = np.array([-math.cos(y / r), math.sin(y / r), 0.0])
    return np.array([x0 + r, 0.0, z]) + r * normal, normal


def wave(y, z, amplitude=0.006, length=0.25):
    """The plane z = 0.10 with a wave along y: height a sin(2 pi y / L), its normal toward +z."""
    slope = amplitude * 2 * math.pi / length * math.cos(2 * math.pi * y / length)
    n = np.array([0.0, -slope, 1.0])
    return np.array([0.3 + z, y, 0.10 + amplitude * math.sin(2 * math.pi * y / length)]), n / np.linalg.norm(n)


def surface_mesh(surface, y_half: float, z_lo: float, z_hi: float, step: float, jitter: float, seed: int):
    """The surface triangulated over its parameters (beyond the raster and its run-outs), interior vertices
    jittered by up to `jitter` (m) in the parameters so the triangles differ in shape."""
    rng = np.random.default_rng(seed)
    ys = np.arange(-y_half - 0.05, y_half + 0.05 + 1e-9, step)
    zs = np.arange(z_lo - 0.02, z_hi + 0.02 + 1e-9, step)
    y, z = np.meshgrid(ys, zs, indexing="ij")
    inner = np.zeros_like(y, dtype=bool)
    inner[1:-1, 1:-1] = True
    y, z = y + inner * rng.uniform(-jitter, jitter, y.shape), z + inner * rng.uniform(-jitter, jitter, z.shape)
    vertices = np.array([surface(a, b)[0] for a, b in zip(y.ravel(), z.ravel())])
    n = len(zs)
    quads = [(i * n + j, (i + 1) * n + j, (i + 1) * n + j + 1, i * n + j + 1) for i in range(len(ys) - 1) for j in range(n - 1)]
    faces = [(a, b, c) for a, b, c, _ in quads] + [(a, c, d) for a, _, c, d in quads]
    return trimesh.Trimesh(vertices, np.array(faces), process=False)


SURFACES = {  # name: (surface, start, raster(y_half, z0, spacing, passes), mesh step)
    "table": (table, READY, (0.13, 0.0, 0.03, 4), 0.02),
    "wave": (wave, READY, (0.13, 0.0, 0.03, 4), 0.005),
    "cylinder": (cylinder, FACING_WALL, (0.10, 0.75, 0.03, 3), 0.01),
}


def spot_on_mesh(mesh, robot, q):
    """Per sample of q (S, N): where the tool axis meets the mesh (NaN: missed) and the tilt (rad)
    between the axis and the face normal there, oriented toward the tool."""
    tcp = np.array([robot.fk(row) @ TOOL for row in q])
    origins, axes = tcp[:, :3, 3], tcp[:, :3, 2]
    locations, rays, faces = mesh.ray.intersects_location(origins, axes, multiple_hits=False)
    spot, tilt = np.full((len(q), 3), np.nan), np.full(len(q), np.nan)
    spot[rays] = locations
    normals = mesh.face_normals[faces]
    normals *= np.sign(np.einsum("ij,ij->i", normals, -axes[rays]))[:, None]
    tilt[rays] = np.arccos(np.clip(np.einsum("ij,ij->i", axes[rays], -normals), -1, 1))
    return spot, tilt


@pytest.mark.parametrize("name", SURFACES)
@pytest.mark.parametrize("speed", [0.05, 0.10])
def test_spot_speed_and_alpha_on_a_surface_of_our_own(name, speed):
    surface, start, (y_half, z0, spacing, passes), step = SURFACES[name]
    points, normals, spray = raster(surface, y_half, z0, spacing, passes, 0.01)
    robot = fc.RobotModel.builtin("panda")
    max_angle = math.radians(10)
    path = fc.plan_path(robot, points, normals, start, offset=0.10, max_angle=max_angle, tool=TOOL,
                        passes=np.zeros(len(points), dtype=np.int32))
    assert path.feasible, path.reason
    tr = fc.time_trajectory(robot, path.joints, speed=speed, tool=TOOL, sample_period=0.005, offset=0.10,
                            spray=spray.tolist())
    mesh = surface_mesh(surface, y_half, z0, z0 + (passes - 1) * spacing, step, 0.2 * step, seed=len(name))
    spot, tilt = spot_on_mesh(mesh, robot, np.asarray(tr.q))
    assert np.isfinite(spot).all()
    assert tilt.max() <= max_angle + math.radians(0.5)  # the mesh's facets are within 0.5 deg of the surface
    on = (np.asarray(tr.spray)[1:] == 1) & (np.asarray(tr.spray)[:-1] == 1)
    step_length = np.linalg.norm(np.diff(spot, axis=0), axis=1)
    v = step_length / np.diff(np.asarray(tr.time))
    within = step_length[on & (np.abs(v - speed) <= 0.05 * speed)].sum() / step_length[on].sum()
    assert within >= 0.95, tr.slowdowns
    assert v[on].max() <= 1.05 * speed
    assert tr.within_5pct_on_pass == pytest.approx(within, abs=0.02)  # the timer's ideal spot against the mesh's


def plan_job(job_path: Path):
    job = fc.load_job(job_path)
    mesh = fc.load_mesh(job.mesh.file, units=job.mesh.units)
    config = job.to_config(mesh)
    # Timing is judged here, not collisions (the corner's wrist meets its walls: test_cli checks that).
    config.collision.enabled = False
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
    # The surface normal as the planner measures alpha: area-weighted vertex normals interpolated
    # barycentrically over the face hit (computed here independently with trimesh).
    corners = world.vertices[world.faces[faces]]
    weights = trimesh.triangles.points_to_barycentric(corners, locations)
    area_normals = np.cross(world.vertices[world.faces[:, 1]] - world.vertices[world.faces[:, 0]],
                            world.vertices[world.faces[:, 2]] - world.vertices[world.faces[:, 0]])
    vertex_normals = np.zeros_like(world.vertices)
    for c in range(3):
        np.add.at(vertex_normals, world.faces[:, c], area_normals / 2)
    vertex_normals /= np.linalg.norm(vertex_normals, axis=1, keepdims=True)
    normals = np.einsum("ij,ijk->ik", weights, vertex_normals[world.faces[faces]])
    normals = r.normal_sign * normals / np.linalg.norm(normals, axis=1, keepdims=True)
    tilt[rays] = np.arccos(np.clip(np.einsum("ij,ij->i", axes[rays], -normals), -1, 1))
    distance = np.linalg.norm(spot - origins, axis=1)
    return spot, tilt, distance


def check_timed_samples(job, mesh, config, r):
    """What must hold on every timed sample of a feasible plan, measured here."""
    spot, tilt, distance = measured_spot(job, mesh, config, r)
    hit = np.isfinite(spot[:, 0])
    assert r.metrics["samples_off_surface"] == np.count_nonzero(~hit)
    # Judged: every painted sample (spraying, its axis on the part), whatever waypoints it lies between:
    # a run-out or a lone stroke's lead-in over the part paints as its pass does. Spray-off samples lay no
    # paint; their tilt is reported apart.
    spray, wp_spray = np.asarray(r.traj_spray), np.asarray(r.wp_spray)
    judged = hit & (spray == 1)
    assert np.max(tilt[judged]) <= math.radians(job.task.max_angle_deg) + 1e-6
    assert np.max(np.abs(distance[judged] - job.task.offset)) <= 0.01  # the band is a few mm (derived tolerance)
    assert r.metrics["max_psi_samples_deg"] == pytest.approx(math.degrees(np.max(tilt[judged])), abs=1e-4)
    spray_off = hit & (spray == 0)
    assert r.metrics["max_psi_spray_off_deg"] == pytest.approx(math.degrees(np.max(tilt[spray_off], initial=0)), abs=1e-4)
    np.testing.assert_allclose(np.asarray(r.traj_psi), tilt, atol=1e-6)
    np.testing.assert_allclose(np.asarray(r.traj_spot), spot, atol=1e-6)
    # The spray flag follows the pattern: a sample sprays only between two spraying waypoints.
    k = np.clip(np.searchsorted(np.asarray(r.waypoint_time), np.asarray(r.traj_time), side="right") - 1, 0, len(wp_spray) - 2)
    assert (spray <= wp_spray[k] * wp_spray[k + 1]).all()
    # The cap holds: on a pass the spot never runs more than 5 % over task.speed.
    t = np.asarray(r.traj_time)
    speed = np.linalg.norm(np.diff(spot, axis=0), axis=1) / np.diff(t)
    on = (spray[1:] == 1) & (spray[:-1] == 1) & hit[1:] & hit[:-1]
    assert speed[on].max() <= 1.05 * job.task.speed
    # The planner's own figure agrees with the one measured here, over the steps between two painted
    # samples (past the part's edge, where the axis misses it, the gun speeds up and slows down unseen).
    step = np.linalg.norm(np.diff(spot, axis=0), axis=1)
    within = step[on & (np.abs(speed - job.task.speed) <= 0.05 * job.task.speed)].sum() / step[on].sum()
    assert r.metrics["spot_within_5pct_on_pass"] == pytest.approx(within, abs=0.01)
    return within


@pytest.mark.parametrize("example", EXAMPLES, ids=lambda e: e.name)
def test_bundled_job_holds_alpha_and_the_standoff_on_every_sample(example):
    job, mesh, config, r = plan_job(example.job(1))
    if not r.feasible and r.failed_stage == "path" and r.reason.startswith("timed trajectory"):
        # The planner caught a sample outside alpha or the standoff: it must say when and where.
        assert "at t = " in r.reason and "(waypoints " in r.reason
        return
    assert r.feasible, r.reason
    check_timed_samples(job, mesh, config, r)


def plan_corpus_case(name, tmp_path):
    """(job, mesh, config, result) of the corpus case `name` (tests/corpus/cases.py), planned."""
    from corpus import cases

    job = load_job(cases.write_case(cases.CASES_BY_NAME[name], tmp_path))
    mesh = fc.load_mesh(job.mesh.file, units=job.mesh.units)
    config = job.to_config(mesh)
    return job, mesh, config, fc.Planner(config).plan(mesh)


def test_lone_strokes_run_outs_over_the_part_are_judged_as_painted(tmp_path):
    # A corpus case whose passes are cut down to one cell in places: each such cell is stroked along its
    # pass's line, its lead-in and run-out lying on the part (flagged off_part, being no cell's). Every
    # painted sample is judged there too (check_timed_samples: alpha, the standoff, the spot figure): the
    # run-outs used to be left out of all three, and leaned up to 16 deg over the part unseen.
    job, mesh, config, r = plan_corpus_case("concave_trough-reg-upright", tmp_path)
    assert r.feasible, r.reason
    off_part = np.asarray(r.wp_off_part)
    k = np.clip(np.searchsorted(np.asarray(r.waypoint_time), np.asarray(r.traj_time), side="right") - 1, 0,
                len(off_part) - 2)
    painted = (np.asarray(r.traj_spray) == 1) & np.isfinite(np.asarray(r.traj_psi))
    assert np.count_nonzero(painted & ((off_part[k] != 0) | (off_part[k + 1] != 0))) > 100
    check_timed_samples(job, mesh, config, r)


def test_gui_colours_the_spot_by_its_speed():
    from freecover_cpp.gui.scene import SPOT_FAST, SPOT_OFF, SPOT_ON_SPEED, SPOT_SLOW, spot_speed_colors

    spot = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0], [np.nan] * 3], dtype=float)
    points, colors = spot_speed_colors(spot, np.array([0.1, 0.05, 0.2, 0.1, 0.1]), np.array([1, 1, 1, 0, 1]), 0.1)
    assert len(points) == 4  # the missed sample is left out
    assert [tuple(c) for c in colors] == [SPOT_ON_SPEED, SPOT_SLOW, SPOT_FAST, SPOT_OFF]


def test_a_profile_too_long_to_sample_fails_the_plan_instead_of_sampling_forever():
    """A profile that would need more than a million samples fails the plan at the path stage, saying
    so, with a trajectory of one sample. Before that guard, the bundled cone turned its back to the
    robot at x 0.35 m (a placement candidate) got a profile that came to rest before the end of the
    path; sampling its infinite last interval took 20+ GB and crashed the process. TOPP-RA now holds
    each interval's end too, and that pose plans; the guard is tested with limits a million times
    lower (a 10 ms sample period then needs far more than a million samples)."""
    job = load_job(next(e for e in EXAMPLES if e.name == "cone").job(1))
    turned = dataclasses.replace(job, mesh=dataclasses.replace(job.mesh, pose=Pose(xyz=(0.35, 0.0, 0.005),
                                                                                     rpy_deg=(90.0, -30.0, 90.0))))
    mesh = placement.load_context(job).mesh
    result = fc.Planner(turned.to_config()).plan(mesh)
    assert result.feasible or "profile" in result.reason
    assert len(result.traj_time) <= 1 + result.traj_time[-1] / job.timing.sample_period + 1
    limits = dataclasses.replace(job.robot.limits, velocity_scale=1e-6, acceleration_scale=1e-6, jerk_scale=1e-6)
    slow = dataclasses.replace(job, robot=dataclasses.replace(job.robot, limits=limits))
    result = fc.Planner(slow.to_config()).plan(mesh)
    assert not result.feasible
    assert result.failed_stage == "path"
    assert "more than 1000000 samples" in result.reason
    assert len(result.traj_time) == 1


def test_smoothing_is_kept_where_only_spray_off_samples_lean_past_alpha(tmp_path):
    # A corpus case whose smoothed curve leans past alpha between two nodes of a connecting move only (spray
    # off: no paint lands there, so it is not held to alpha; Stage B's nodes were kept around it before):
    # the whole smoothing is kept, every painted sample within alpha, the spray-off tilt reported apart.
    job, mesh, config, r = plan_corpus_case("bulged_panel-irr-upright_side", tmp_path)
    assert r.feasible, r.reason
    assert r.path_smoothing_refused == "" and r.path_smoothing_held == 0
    metrics = dict(r.metrics)
    assert metrics["max_psi_spray_off_deg"] > job.task.max_angle_deg >= metrics["max_psi_samples_deg"]
    check_timed_samples(job, mesh, config, r)
    on_part = np.asarray(r.wp_off_part) == 0
    joints, nodes = np.asarray(r.joints)[on_part], np.asarray(r.cell_q)[np.asarray(r.wp_cell)[on_part]]
    assert np.count_nonzero(~np.all(joints == nodes, axis=1)) >= 0.5 * len(joints)  # most of the path is smoothed
    tcp = np.array([config.robot.fk(q) @ np.asarray(config.tool) for q in np.concatenate([joints, nodes])])
    spots = tcp[:, :3, 3] + job.task.offset * tcp[:, :3, 2]
    assert np.linalg.norm(spots[: len(joints)] - spots[len(joints):], axis=1).max() <= 1e-4 + 1e-9
