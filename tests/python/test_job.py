"""job.yaml parsing: defaults, every class of bad input as a one-line file:line: key error, round trip."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

import freecover_cpp as fc
from freecover_cpp.examples import EXAMPLES, example_job
from freecover_cpp.job import READY_POSE, JobError, Pose, dump_job, load_job


def write_job(folder: Path, text: str, mesh: str = "plate.obj") -> Path:
    """job.yaml with `text` in folder, next to a (one-triangle) mesh file if there is none."""
    mesh_path = folder / mesh
    if not mesh_path.exists():
        mesh_path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    path = folder / "job.yaml"
    path.write_text(text)
    return path


def error_of(path: Path) -> str:
    with pytest.raises(JobError) as info:
        load_job(path)
    message = str(info.value)
    assert "\n" not in message
    return message


MINIMAL = "mesh:\n  file: plate.obj\nsurface:\n  type: SoT\n"


def test_minimal_job_gets_the_documented_defaults(tmp_path):
    job = load_job(write_job(tmp_path, MINIMAL))
    assert job.mesh.file == (tmp_path / "plate.obj").resolve()
    assert job.mesh.units == "m" and job.mesh.pose == Pose()
    assert job.surface.type == "SoT" and job.surface.tool_side == "auto"
    assert job.robot.model == "panda" and job.robot.urdf is None
    assert job.robot.start == READY_POSE
    assert job.robot.tool.xyz == (0.0, 0.0, 0.10)
    assert (job.task.offset, job.task.max_angle_deg, job.task.cell, job.task.speed) == (0.10, 10.0, (0.01, 0.01), 0.10)
    # The spacing follows from the default spray (gaussian, 6 cm): the widest spacing within +-2 % ripple
    # also 5 % either side of it, in whole rows of the 1 cm cells: 20 mm (see test_coat.py).
    assert job.task.pattern.kind == "raster" and job.task.pattern.spacing == 0.02
    assert job.task.pattern.direction_deg is None
    assert (job.feasibility.step_deg, job.feasibility.seed) == (0.5, 1)
    assert job.output == (tmp_path / "out" / "job").resolve()


def test_the_documented_example_job_parses(tmp_path):
    (tmp_path / "vase.stl").write_text("solid x\nendsolid x\n")
    text = """
mesh:
  file: vase.stl
  units: mm
  pose: {xyz: [0.55, 0.0, 0.10], rpy_deg: [0, 0, 90]}
surface:
  type: SoR
  frame: {xyz: [0, 0, 0], rpy_deg: [0, 0, 0]}
  tool_side: auto
robot:
  model: panda
  urdf: null
  base_link: null
  tip_link: null
  tool: {xyz: [0, 0, 0.10], rpy_deg: [0, 0, 0]}
  start: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
task:
  offset: 0.10
  max_angle_deg: 10
  cell: [0.01, 0.01]
  pattern: {kind: raster, spacing: 0.03, direction_deg: auto}
  speed: 0.10
feasibility:
  step_deg: 0.5
  seed: 1
output: out/vase
"""
    job = load_job(write_job(tmp_path, text, mesh="vase.stl"))
    assert job.mesh.scale == 0.001
    assert job.output == (tmp_path / "out" / "vase").resolve()
    np.testing.assert_allclose(job.mesh.pose.matrix()[:3, 0], [0, 1, 0], atol=1e-12)  # yaw 90: x -> y
    np.testing.assert_allclose(job.mesh.pose.matrix()[:3, 3], [0.55, 0.0, 0.10])


def test_pose_matrix_is_urdf_rpy():
    t = Pose(xyz=(1.0, 2.0, 3.0), rpy_deg=(90.0, 0.0, 90.0)).matrix(scale=0.5)
    rx = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]])
    rz = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]])
    np.testing.assert_allclose(t[:3, :3], rz @ rx, atol=1e-12)
    np.testing.assert_allclose(t[:3, 3], [0.5, 1.0, 1.5])


@pytest.mark.parametrize("example", EXAMPLES, ids=lambda e: e.name)
def test_bundled_jobs_load(example):
    for arrangement in (1, 2, 3):
        job = load_job(example.job(arrangement))
        assert job.surface.type == example.surface_type
        assert job.mesh.units == example.units and job.mesh.file.name == example.mesh_file
        assert job.task.offset == 0.10 and job.task.max_angle_deg == 10
    default, first = load_job(example_job(example.name)).resolved(), load_job(example.job(1)).resolved()
    assert {**default, "output": None} == {**first, "output": None}  # only the default output name differs


@pytest.mark.parametrize(
    "body, expected",
    [
        # missing required keys
        ("mesh:\n  units: m\nsurface:\n  type: SoT\n", r"job.yaml:1: mesh.file: required key missing"),
        ("mesh:\n  file: plate.obj\n", r"job.yaml:1: surface: required key missing"),
        ("mesh:\n  file: plate.obj\nsurface:\n  frame: {}\n", r"job.yaml:3: surface.type: required key missing"),
        # misspelled keys, with a suggestion
        (MINIMAL + "task:\n  ofset: 0.1\n", r"job.yaml:6: task.ofset: unknown key; did you mean 'offset'\?"),
        (MINIMAL + "feasability: {seed: 2}\n", r"job.yaml:5: feasability: unknown key; did you mean 'feasibility'\?"),
        (MINIMAL + "task: {max_angle: 10}\n", r"job.yaml:5: task.max_angle: unknown key; did you mean 'max_angle_deg'\?"),
        ("mesh:\n  file: plate.obj\n  pose: {xyz: [0, 0, 0], rpy: [0, 0, 0]}\nsurface: {type: SoT}\n",
         r"job.yaml:3: mesh.pose.rpy: unknown key; did you mean 'rpy_deg'\?"),
        (MINIMAL + "task:\n  offset: 0.1\n  offset: 0.2\n", r"job.yaml:7: task.offset: duplicate key"),
        # wrong types
        (MINIMAL + "task:\n  offset: ten\n", r"job.yaml:6: task.offset: expected a number \(m\), got 'ten'"),
        (MINIMAL + "task:\n  offset: true\n", r"job.yaml:6: task.offset: expected a number"),
        (MINIMAL + "task: 5\n", r"job.yaml:5: task: expected a mapping"),
        (MINIMAL + "task:\n  cell: [0.01, 0.01, 0.01]\n", r"job.yaml:6: task.cell: expected 2 numbers, got 3"),
        (MINIMAL + "feasibility:\n  seed: 1.5\n", r"job.yaml:6: feasibility.seed: expected an integer"),
        (MINIMAL + "robot:\n  start: [0, 0, x]\n", r"job.yaml:6: robot.start\[2\]: expected a number"),
        ("mesh:\n  file: plate.obj\nsurface:\n  type: SoX\n", r"job.yaml:4: surface.type: must be one of SoT, SoR, SoTR, got 'SoX'"),
        # units
        ("mesh:\n  file: plate.obj\n  units: feet\nsurface: {type: SoT}\n", r"job.yaml:3: mesh.units: must be one of m, cm, mm, in, got 'feet'"),
        # out of range
        (MINIMAL + "task:\n  max_angle_deg: 95\n", r"job.yaml:6: task.max_angle_deg: must be between 0 and 90 \(exclusive\), got 95"),
        (MINIMAL + "task:\n  max_angle_deg: 90\n", r"job.yaml:6: task.max_angle_deg: must be between 0 and 90"),
        (MINIMAL + "task:\n  max_angle_deg: 0\n", r"job.yaml:6: task.max_angle_deg: must be between 0 and 90"),
        (MINIMAL + "task:\n  offset: -0.1\n", r"job.yaml:6: task.offset: must be > 0 m, got -0.1"),
        (MINIMAL + "task:\n  speed: 0\n", r"job.yaml:6: task.speed: must be > 0 m/s, got 0"),
        (MINIMAL + "task:\n  cell: [0.01, -0.01]\n", r"job.yaml:6: task.cell: cell sizes must be > 0 m"),
        (MINIMAL + "task:\n  pattern: {spacing: -0.03}\n", r"job.yaml:6: task.pattern.spacing: must be > 0 m, got -0.03"),
        (MINIMAL + "task:\n  pattern: {direction_deg: north}\n", r"job.yaml:6: task.pattern.direction_deg: expected 'auto' or a number"),
        (MINIMAL + "feasibility:\n  step_deg: 0\n", r"job.yaml:6: feasibility.step_deg: must be > 0 deg, got 0"),
        (MINIMAL + "feasibility:\n  step_deg: -1\n", r"job.yaml:6: feasibility.step_deg: must be > 0 deg"),
        (MINIMAL + "path:\n  epsilon: 2\n", r"job.yaml:6: path.epsilon: must be in \(0, 1\]"),
        # files
        ("mesh:\n  file: missing.stl\nsurface: {type: SoT}\n", r"job.yaml:2: mesh.file: no such file 'missing.stl'"),
        (MINIMAL + "robot:\n  urdf: arm.urdf\n", r"job.yaml:6: robot.urdf: no such file 'arm.urdf'"),
        (MINIMAL + "robot:\n  base_link: panda_link0\n", r"job.yaml:6: robot.base_link: only used with robot.urdf"),
        # not YAML / not a job
        (MINIMAL + "task: [1, 2\n", r"job.yaml:\d+: YAML syntax error"),
        ("", r"job.yaml:1: the job file is empty"),
        ("- 1\n- 2\n", r"job.yaml:1: the job file is not a mapping of sections \(mesh, surface"),
    ],
)
def test_bad_job_gives_file_line_key_message(tmp_path, body, expected):
    message = error_of(write_job(tmp_path, body))
    assert re.search(expected, message), message
    assert message.startswith(str(tmp_path / "job.yaml"))


def test_urdf_robot_needs_links_and_start(tmp_path):
    (tmp_path / "arm.urdf").write_text("<robot name='x'/>")
    assert "robot.base_link: required when robot.urdf is given" in error_of(
        write_job(tmp_path, MINIMAL + "robot:\n  urdf: arm.urdf\n"))
    assert "robot.start: required key missing" in error_of(
        write_job(tmp_path, MINIMAL + "robot:\n  urdf: arm.urdf\n  base_link: a\n  tip_link: b\n"))
    assert "give either robot.model or robot.urdf" in error_of(
        write_job(tmp_path, MINIMAL + "robot:\n  model: panda\n  urdf: arm.urdf\n  base_link: a\n  tip_link: b\n"))


def test_job_error_is_an_invalid_input_error():
    assert issubclass(JobError, fc.InvalidInputError)


def test_missing_job_file_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError):
        load_job(tmp_path / "nope.yaml")


def test_cell_may_be_one_number_and_enumerations_ignore_case(tmp_path):
    job = load_job(write_job(tmp_path, "mesh: {file: plate.obj, units: MM}\nsurface: {type: sotr, tool_side: FLIP}\n"
                                       "task: {cell: 0.02, pattern: {kind: Spiral, direction_deg: 30}}\n"))
    assert job.task.cell == (0.02, 0.02)
    assert (job.mesh.units, job.surface.type, job.surface.tool_side) == ("mm", "SoTR", "flip")
    assert job.task.pattern.kind == "spiral" and job.task.pattern.direction_deg == 30.0


def test_dump_and_load_round_trip(tmp_path):
    original = load_job(write_job(tmp_path, MINIMAL + "task:\n  pattern: {direction_deg: 12.5}\noutput: results/a\n"))
    elsewhere = tmp_path / "saved"
    elsewhere.mkdir()
    dump_job(original.resolved(base_dir=elsewhere), elsewhere / "copy.yaml")
    reloaded = load_job(elsewhere / "copy.yaml")
    assert reloaded.resolved(base_dir=tmp_path) == original.resolved()
    assert reloaded.mesh == original.mesh and reloaded.task == original.task and reloaded.output == original.output
    # and a second dump is byte-identical to the first
    dump_job(reloaded.resolved(), elsewhere / "again.yaml")
    assert (elsewhere / "again.yaml").read_bytes() == (elsewhere / "copy.yaml").read_bytes()


@pytest.mark.parametrize("example", EXAMPLES, ids=lambda e: e.name)
def test_bundled_jobs_round_trip(tmp_path, example):
    job = load_job(example.job(2))
    dump_job(job.resolved(base_dir=tmp_path), tmp_path / "job.yaml")
    assert load_job(tmp_path / "job.yaml").resolved(base_dir=job.path.parent) == job.resolved()


# --- to_config: needs the C++ PlannerConfig ---------------------------------------------------


def test_to_config_converts_units_and_angles(plate_job, plate_mesh):
    job = load_job(plate_job)
    cfg = job.to_config(plate_mesh)
    np.testing.assert_allclose(np.asarray(cfg.surface_frame)[:3, 3], [0, -0.15, 0])  # mm -> m
    np.testing.assert_allclose(np.asarray(cfg.mesh_pose)[:3, 3], [0.5, 0.0, 0.2])  # pose is in metres
    np.testing.assert_allclose(np.asarray(cfg.tool)[:3, 3], [0, 0, 0.10])
    assert cfg.task.max_angle == pytest.approx(math.radians(10))
    assert cfg.feasibility.step == pytest.approx(math.radians(0.5))
    assert (cfg.du, cfg.dv, cfg.task.offset, cfg.speed) == (0.02, 0.02, 0.1, 0.10)
    assert cfg.pattern.direction is None and cfg.pattern.spacing == 0.04
    assert str(cfg.surface_type).endswith("SoT")
    np.testing.assert_allclose(cfg.start, READY_POSE)
    assert cfg.validate() == []


def test_to_config_rejects_wrong_start_length(plate_job):
    plate_job.write_text(plate_job.read_text() + "robot:\n  start: [0, 0, 0]\n")
    with pytest.raises(JobError, match=r"job.yaml:\d+: robot.start: expected 7 joint values"):
        load_job(plate_job).to_config()


def test_to_config_names_an_unknown_builtin_robot(plate_job):
    plate_job.write_text(plate_job.read_text() + "robot:\n  model: ur5\n")
    with pytest.raises(JobError, match=r"job.yaml:14: robot.model: "):
        load_job(plate_job).to_config()


def test_to_config_catches_a_frame_in_the_wrong_units(plate_job, plate_mesh):
    plate_job.write_text(plate_job.read_text().replace("units: mm", "units: m"))  # frame y = -150 m now
    with pytest.raises(JobError, match=r"job.yaml:7: surface.frame.xyz: S_f origin is .* m from the part"):
        load_job(plate_job).to_config(plate_mesh)


def test_extended_defaults_match_the_cpp_defaults(tmp_path):
    job = load_job(write_job(tmp_path, MINIMAL))
    cpp = fc.PlannerConfig()
    assert job.feasibility.max_jcells_per_pair == cpp.feasibility.max_jcells_per_pair
    assert job.feasibility.max_jcells_per_edge == cpp.feasibility.max_jcells_per_edge
    assert job.path_options.epsilon == pytest.approx(cpp.path.epsilon)
    assert job.path_options.max_smoothing_rounds == cpp.path.max_smoothing_rounds
    assert job.timing.sample_period == pytest.approx(cpp.timing.sample_period)
    assert math.radians(job.task.pattern.direction_step_deg) == pytest.approx(cpp.pattern.direction_step)
