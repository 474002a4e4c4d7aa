"""The coat: job.yaml's spray section, the spacing it implies, and coat.ply / coat.png / report.json
from a real plan on a plate."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import freecover_cpp as fc
from freecover_cpp import _core
from freecover_cpp.job import FLAT_COAT_RIPPLE, JobError, dump_job, load_job


def with_spray(job_path, spray: str, spacing: str = "spacing: 0.04") -> None:
    """Rewrites conftest's plate job with `spacing` for its pattern spacing and a spray section."""
    from conftest import PLATE_JOB

    job_path.write_text(PLATE_JOB.replace("spacing: 0.04", spacing) + "spray:\n" + spray)


@pytest.mark.parametrize("spray, line, message", [
    ("  profile: cone\n", 14, "spray.profile: must be one of gaussian, beta"),
    ("  width: -0.05\n", 14, "spray.width: must be > 0 m"),
    ("  flow: -1\n", 14, "spray.flow: must be >= 0"),
    ("  overshoot: fast\n", 14, "spray.overshoot: expected a number"),
    ("  overshoot: -0.01\n", 14, "spray.overshoot: must be >= 0 m or auto"),
    ("  beta: 0.5\n", 14, "spray.beta: must be >= 1"),
    ("  profile: gaussian\n  widht: 0.05\n", 15, "spray.widht: unknown key; did you mean 'width'?"),
])
def test_bad_spray_key_names_file_line_and_key(plate_job, spray, line, message):
    with_spray(plate_job, spray)
    with pytest.raises(JobError) as error:
        load_job(plate_job)
    assert str(error.value).startswith(f"{plate_job}:{line}: ")
    assert message in str(error.value)


def test_spray_defaults_and_auto_overshoot(plate_job):
    job = load_job(plate_job)
    assert (job.spray.profile, job.spray.width, job.spray.flow, job.spray.overshoot) == ("gaussian", 0.06, 1.0, None)
    assert job.to_config().spray.resolved_overshoot() == pytest.approx(0.03)
    with_spray(plate_job, "  profile: beta\n  width: 0.08\n  flow: 2.5\n  overshoot: 0.02\n  beta: 3\n")
    cfg = load_job(plate_job).to_config()
    assert (cfg.spray.profile, cfg.spray.width, cfg.spray.flow, cfg.spray.beta) == ("beta", 0.08, 2.5, 3.0)
    assert cfg.spray.resolved_overshoot() == pytest.approx(0.02)
    assert _core.PlannerConfig.from_text(cfg.to_text()).spray.profile == "beta"  # planner_config.txt round trip
    assert _core.PlannerConfig.from_text(cfg.to_text()).spray.overshoot == pytest.approx(0.02)


@pytest.mark.parametrize("profile", ["gaussian", "beta"])
def test_default_spacing_is_the_flat_coat_spacing(plate_job, profile):
    with_spray(plate_job, f"  profile: {profile}\n  width: 0.1\n", spacing="")  # flat spacing > the 2 cm cells
    job = load_job(plate_job)
    cell = job.task.cell[0]
    assert job.task.cell == (cell, cell)
    # Whole rows of the square cells, as a raster along a grid axis keeps the spacing.
    assert job.task.pattern.spacing == pytest.approx(_core.flat_coat_spacing(job.spray.options(), FLAT_COAT_RIPPLE, cell))
    assert job.task.pattern.spacing / cell == pytest.approx(round(job.task.pattern.spacing / cell))
    assert _core.predicted_ripple(job.spray.options(), job.task.pattern.spacing) <= FLAT_COAT_RIPPLE
    assert job.warnings == ()
    # The resolved job writes the spacing out, so a dumped job reads back the same.
    dump_job(job.resolved(), plate_job.parent / "again.yaml")
    assert load_job(plate_job.parent / "again.yaml").task.pattern.spacing == job.task.pattern.spacing


def test_spacing_that_leaves_stripes_is_warned_about(plate_job):
    with_spray(plate_job, "  width: 0.06\n", spacing="spacing: 0.05")
    (warning,) = load_job(plate_job).warnings
    assert warning.startswith(f"{plate_job}:12: task.pattern.spacing: 0.05 m leaves stripes")
    with_spray(plate_job, "  width: 0.2\n", spacing="spacing: 0.05")
    assert load_job(plate_job).warnings == ()


def plate_grid(step: float = 0.01) -> fc.Mesh:
    """plate_job's 300 x 200 mm plate (mesh frame, m) as a grid of `step`, normals toward -x."""
    y, z = np.meshgrid(np.arange(-0.15, 0.15 + 1e-9, step), np.arange(0.0, 0.2 + 1e-9, step))
    vertices = np.column_stack([np.zeros(y.size), y.ravel(), z.ravel()])
    idx = np.arange(y.size).reshape(y.shape)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    return fc.Mesh(vertices, np.vstack([np.column_stack([a, c, b]), np.column_stack([a, d, c])]))


# The grid plate lying flat (its normal -x turned to +z), below the Panda's ready pose.
FLAT_PLATE_JOB = """\
mesh: {file: plate.ply, units: m, pose: {xyz: [0.4, 0, 0.1], rpy_deg: [0, 90, 0]}}
surface: {type: SoT}
task: {offset: 0.1, cell: [0.02, 0.02], pattern: {spacing: 0.03}}
path: {roll: minimal_change}
spray: {width: 0.085, flow: 2.0}
"""


def test_plan_writes_a_coat_that_trimesh_reads(tmp_path):
    import trimesh

    from freecover_cpp.outputs import write_outputs

    mesh = plate_grid()
    trimesh.Trimesh(mesh.vertices, mesh.faces, process=False).export(tmp_path / "plate.ply")
    (tmp_path / "job.yaml").write_text(FLAT_PLATE_JOB)
    job = load_job(tmp_path / "job.yaml")
    config = job.to_config(mesh)
    result = _core.Planner(config).plan(mesh)
    assert result.feasible, result.reason
    thickness = np.asarray(result.coat_thickness)
    assert thickness.shape == (len(mesh.vertices),) and thickness.max() > 0
    out = write_outputs(tmp_path / "out", job, mesh, config.robot, result, config=config)
    assert {"coat.ply", "coat.png"} <= {p.name for p in out.iterdir()}
    ply = trimesh.load(out / "coat.ply", process=False)
    np.testing.assert_allclose(ply.metadata["_ply_raw"]["vertex"]["data"]["thickness"], thickness, rtol=1e-6)
    np.testing.assert_array_equal(ply.faces, mesh.faces)
    coat = json.loads((out / "report.json").read_text())["coat"]
    for key in ("mean_um", "std_um", "cv", "min_um", "max_um", "within_10pct"):
        assert coat[key] == pytest.approx(result.coat[key])
    # The band of width / 2 along the edge is left out, the rest counted.
    counted = np.asarray(result.coat_counted, dtype=bool)
    y, z = mesh.vertices[:, 1], mesh.vertices[:, 2]
    inside = (np.abs(y) <= 0.15 - 0.0425) & (z >= 0.0425) & (z <= 0.2 - 0.0425)
    np.testing.assert_array_equal(counted, inside)
    # No more paint than the gun sprayed: the plate's paint volume is at most flow * duration.
    area = 1e-4 * np.where(np.isclose(np.abs(y), 0.15), 0.5, 1.0) * np.where(np.isclose(z, 0) | np.isclose(z, 0.2), 0.5, 1.0)
    assert float((thickness * area).sum()) <= 2.0 * result.traj_time[-1] * 1.01


def test_simulate_coat_at_points_matches_the_vertices_and_statistics_weigh_area():
    mesh = plate_grid(0.005)  # normals -x
    gun = np.eye(4)
    gun[:3, :3] = [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]  # TCP z along +x: onto the plate from x = -0.1
    poses = []
    for y in np.linspace(-0.1, 0.1, 201):
        pose = gun.copy()
        pose[:3, 3] = [-0.1, y, 0.1]
        poses.append(pose)
    times = list(np.arange(len(poses)) * 0.01)
    spray = _core.SprayOptions()
    at_vertices = _core.simulate_coat(mesh, poses, times, spray, 0.1)
    normals = np.tile([-1.0, 0.0, 0.0], (len(mesh.vertices), 1))
    at_points = _core.simulate_coat(mesh, poses, times, spray, 0.1, points=mesh.vertices, normals=normals)
    np.testing.assert_allclose(at_points, at_vertices, rtol=1e-9, atol=1e-12)
    assert at_vertices.max() > 0
    with pytest.raises(_core.InvalidInputError, match="both points and normals"):
        _core.simulate_coat(mesh, poses, times, spray, 0.1, points=mesh.vertices)
    stats = _core.coat_statistics(np.array([1.0, 2.0, 9.0]), np.array([1.0, 3.0, 5.0]), [1, 1, 0])
    assert stats["mean_um"] == pytest.approx(7.0 / 4.0) and stats["area_m2"] == pytest.approx(4.0)
    assert stats["within_10pct"] == 0.0  # 1 and 2 are both more than 10 % from 1.75
