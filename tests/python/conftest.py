"""Shared fixtures for the driver tests: a small job on a flat plate, a stand-in PlanResult for
the output writers, and a runner for the command line as a subprocess."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

# the generated test corpus (tests/corpus) is a plain package next to this folder
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

def one_error_line(process) -> str:
    """The single stderr line of a bad-input run."""
    lines = process.stderr.strip().splitlines()
    assert process.returncode == 2, process.stderr
    assert len(lines) == 1, process.stderr
    assert "Traceback" not in process.stderr
    return lines[0]


PLATE_JOB = """\
mesh:
  file: plate.obj
  units: mm
  pose: {xyz: [0.5, 0.0, 0.2], rpy_deg: [0, 0, 0]}
surface:
  type: SoT
  frame: {xyz: [0, -150, 0], rpy_deg: [0, 0, 0]}
task:
  offset: 0.1
  max_angle_deg: 10
  cell: [0.02, 0.02]
  pattern: {kind: raster, spacing: 0.04}
"""


@pytest.fixture
def plate_job(tmp_path: Path) -> Path:
    """job.yaml for a vertical 300 x 200 mm plate at x = 0.5 m, facing the robot (-x)."""
    vertices = ["v 0 -150 0", "v 0 150 0", "v 0 150 200", "v 0 -150 200"]
    (tmp_path / "plate.obj").write_text("\n".join(vertices + ["f 1 3 2", "f 1 4 3"]) + "\n")
    job = tmp_path / "job.yaml"
    job.write_text(PLATE_JOB)
    return job


@pytest.fixture
def plate_mesh():
    """The plate of plate_job as an fc.Mesh-like object, metres, mesh frame."""
    vertices = np.array([[0, -0.15, 0], [0, 0.15, 0], [0, 0.15, 0.2], [0, -0.15, 0.2]], dtype=float)
    return SimpleNamespace(vertices=vertices, faces=np.array([[0, 2, 1], [0, 3, 2]], dtype=np.int32), warnings=[])


@pytest.fixture
def plate_robot():
    names = [f"panda_joint{i}" for i in range(1, 8)]
    limits = SimpleNamespace(lower=[-2.9] * 7, upper=[2.9] * 7, velocity=[2.175] * 7, acceleration=[10.0] * 7,
                             jerk=[5000.0] * 7)
    return SimpleNamespace(name="panda", dof=7, joint_names=names, limits=limits, limit_warnings=[])


def fake_result(stop_after: str = "") -> SimpleNamespace:
    """A stand-in for fc.PlanResult on the plate (u = height, v along y), with the attributes the
    writers read. stop_after="feasibility" gives a plan that failed there (later stages empty)."""
    du = dv = 0.02
    jk = np.array([(j, k) for j in range(10) for k in range(15)])
    uv = (jk + 0.5) * du
    points = np.column_stack([np.full(len(uv), 0.5), uv[:, 1] - 0.15, 0.2 + uv[:, 0]])
    normals = np.tile([-1.0, 0.0, 0.0], (len(uv), 1))
    component = np.zeros(len(uv), dtype=int)
    component[(jk[:, 0] >= 8) & (jk[:, 1] >= 11)] = -1  # a corner the search did not reach
    component[(jk[:, 0] <= 1) & (jk[:, 1] >= 13)] = 1  # and a small island
    status = ["unreached" if c < 0 else "connected" for c in component]
    result = SimpleNamespace(
        feasible=stop_after == "", reason="", failed_stage=stop_after, normal_sign=1,
        timings_s={"uv_grid": 0.01, "feasibility": 0.5}, du=du, dv=dv, collision=None, collision_margin=0.0,
        cell_jk=jk, cell_uv=uv, cell_points=points, cell_normals=normals, cell_component=component,
        cell_status=status, vertex_uv=np.zeros((4, 2)), c0=np.array([[0, -0.15, 0], [0, 0.15, 0]]),
        uv_boundary=[np.array([[0, 0], [0.2, 0], [0.2, 0.3], [0, 0.3]])], uv_warnings=[],
        edges=np.zeros((0, 2), dtype=int), num_components=2,
        feasibility_stats={"pairs_checked": 300, "jcells_visited": 9000, "pairs_exhausted": 2,
                           "pairs_budget_reached": 0, "start_cell": 7},
        pattern_ok=False, pattern_reason="", pattern_direction=0.0, pattern_passes=0, pattern_breaks=0,
        pattern_note="", pattern_pieces=1, pattern_detours=0, pattern_uncovered=0,
        pattern_uncovered_cells=np.zeros(0, dtype=int), pattern_coverage_radius=0.027, wp_off_part=np.zeros(0, dtype=int),
        wp_cell=np.zeros(0, dtype=int), wp_pass=np.zeros(0, dtype=int), wp_spray=np.zeros(0, dtype=int), wp_uv=np.zeros((0, 2)),
        wp_points=np.zeros((0, 3)), wp_normals=np.zeros((0, 3)), poses=np.zeros((0, 4, 4)),
        joints=np.zeros((0, 7)), psi=np.zeros(0), singularities=[], singularities_found=0,
        singularities_fixed=0, path_reason="", failed_waypoint=-1,
        traj_time=np.zeros(0), traj_q=np.zeros((0, 7)), traj_dq=np.zeros((0, 7)), traj_spray=np.zeros(0, dtype=int),
        traj_spot=np.zeros((0, 3)), traj_spot_speed=np.zeros(0), traj_psi=np.zeros(0), traj_offset=np.zeros(0),
        waypoint_time=np.zeros(0),
        slowdowns=[], metrics={}, coat_thickness=np.zeros(0), coat_counted=[], coat={},
    )
    result.infeasible_regions = []
    if stop_after == "feasibility":
        result.reason = "the connectivity graph has 2 components"
        corner = [int(c) for c in np.flatnonzero(component < 0)]
        result.infeasible_regions = [{
            "cells": corner, "kind": "no_configuration_within_alpha", "reason": "8 cells unreachable (no IK)",
            "evidence": {"ik_seeds_per_cell_min": 16.0, "blocking": "joint limits"},
            "uv_min": np.array([0.16, 0.22]), "uv_max": np.array([0.2, 0.3]),
        }]
        return result
    # A serpentine raster along v at u = 0.01, 0.05, ...: one pass per scan line.
    order = [(j, k) for p, j in enumerate(range(0, 10, 2)) for k in (range(15) if p % 2 == 0 else range(14, -1, -1))]
    cells = np.array([j * 15 + k for j, k in order])
    passes = np.array([j // 2 for j, _ in order])
    tcp_rotation = np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0]], dtype=float)  # z (approach) along +x
    poses = np.tile(np.eye(4), (len(cells), 1, 1))
    poses[:, :3, :3] = tcp_rotation
    poses[:, :3, 3] = points[cells] - 0.1 * tcp_rotation[:, 2]
    result.__dict__.update(
        pattern_ok=True, pattern_direction=np.pi / 2, pattern_passes=5,
        wp_cell=cells, wp_pass=passes, wp_spray=np.ones(len(cells), dtype=int), wp_off_part=np.zeros(len(cells), dtype=int),
        wp_uv=uv[cells], wp_points=points[cells], wp_normals=normals[cells],
        poses=poses, joints=np.linspace(-1, 1, len(cells) * 7).reshape(-1, 7), psi=np.full(len(cells), 0.01),
        singularities=[{"waypoint": 12, "kind": "joint_jump", "fixed": True}], singularities_found=1,
        singularities_fixed=1, traj_time=np.arange(200) * 0.01, traj_q=np.linspace(0, 1, 1400).reshape(200, 7),
        traj_dq=np.full((200, 7), 0.1), traj_spray=np.ones(200, dtype=int),
        traj_spot=np.linspace(0, 0.2, 600).reshape(200, 3), traj_spot_speed=np.full(200, 0.1),
        traj_psi=np.full(200, 0.01), traj_offset=np.full(200, 0.1), waypoint_time=np.linspace(0, 2, len(cells)),
        slowdowns=[{"from_waypoint": 3, "to_waypoint": 5, "speed": 0.05, "limit": "velocity J4",
                    "reason": "a joint limit on the pass"}],
        metrics={"max_psi_deg": 0.57, "avg_psi_deg": 0.57, "max_speed_cm_s": 10.2, "avg_speed_cm_s": 9.8,
                 "avg_accel_cm_s2": 1.1, "exec_time_min": 0.033, "peak_joint_velocity_fraction": 0.4,
                 "min_joint_limit_margin": 0.2, "pass_spacing_mean": 0.04, "pass_spacing_cv": 0.0,
                 "max_psi_samples_deg": 0.6, "max_psi_spray_off_deg": 3.1, "spot_within_5pct_on_pass": 0.97,
                 "spot_min_on_pass_m_s": 0.05},
    )
    return result


@pytest.fixture(scope="session")  # stateless: module fixtures may use it too
def run_cli():
    """Runs `python -m freecover_cpp ARGS...` in cwd; returns the CompletedProcess (text)."""

    def run(*args, cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess:
        return subprocess.run(
            [sys.executable, "-m", "freecover_cpp", *map(str, args)],
            cwd=cwd, capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL,
        )

    return run


@pytest.fixture
def make_result():
    """fake_result as a fixture: make_result() feasible, make_result("feasibility") failed there."""
    return fake_result
