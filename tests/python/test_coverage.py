"""Coverage as a guarantee and the passes' overshoot, end to end on small plates (issue 14)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

import freecover_cpp as fc
from freecover_cpp import job as jobmod
from freecover_cpp import report

# A plate on the table in front of the robot, 0.1 m up, tool from above: u = mesh x (the sweep),
# v = y + 150 mm. Three bands in x (0-80, 80-100, 100-220 mm); the middle one runs on past the
# plate's edge y = 150 mm to y = 450 mm as a 20 mm tab: row 4 of the 20 mm cell rows 0..10, between
# the scan lines on rows 3 and 5 (lines along v). The passes beside it run on along their own lines
# by at most the overshoot plus two spacings (0.03 + 2 * 0.04 m), which covers the tab's first 110 mm;
# the 300 mm tab reaches past that.
TAB_VERTICES = [(-150, 0), (150, 0), (-150, 80), (150, 80), (450, 80), (-150, 100), (150, 100), (450, 100),
                (-150, 220), (150, 220)]  # (y, x) mm
TAB_QUADS = [(1, 2, 4, 3), (3, 4, 7, 6), (4, 5, 8, 7), (6, 7, 10, 9)]

TAB_JOB = """\
mesh:
  file: tab.obj
  units: mm
  pose: {xyz: [0.4, 0.0, 0.1], rpy_deg: [0, 0, 0]}
surface:
  type: SoT
  frame: {xyz: [0, -150, 0], rpy_deg: [0, 90, 0]}
task:
  offset: 0.1
  max_angle_deg: 10
  cell: [0.02, 0.02]
  pattern: {kind: raster, spacing: 0.04, direction_deg: 90}
"""


# A smaller plate without a tab, 160 x 120 mm, that Stage D plans end to end.
PLATE_VERTICES = [(-60, 0), (60, 0), (-60, 160), (60, 160)]
PLATE_QUADS = [(1, 2, 4, 3)]
# The same plate with a 20 x 40 mm spike on its edge y = 60 mm at x = 60..80 mm: with lines along u (x) on
# rows 1, 3, 5 and 7 of the 20 mm cells, the last line crosses only the spike's outer cell, 40 mm from the
# line before it: a pass of one waypoint between two connecting moves.
SPIKE_VERTICES = PLATE_VERTICES + [(-60, 60), (60, 60), (-60, 80), (60, 80), (100, 60), (100, 80)]
SPIKE_QUADS = [(1, 2, 6, 5), (5, 6, 8, 7), (7, 8, 4, 3), (6, 9, 10, 8)]
# shape: (vertices (y, x) mm, quads, S_f's offset, the pattern's direction key)
SHAPES = {"tab": (TAB_VERTICES, TAB_QUADS, "[0, -150, 0]", ", direction_deg: 90"),
          "plate": (PLATE_VERTICES, PLATE_QUADS, "[0, -60, 0]", ""),
          "spike": (SPIKE_VERTICES, SPIKE_QUADS, "[0, -60, 0]", ", direction_deg: 0")}


def write_tab_job(folder: Path, extra: str = "", shape: str = "tab") -> Path:
    vertices, quads, frame, direction = SHAPES[shape]
    lines = [f"v {x} {y} 0" for y, x in vertices]
    lines += [f"f {a} {c} {b}\nf {a} {d} {c}" for a, b, c, d in quads]
    (folder / "tab.obj").write_text("\n".join(lines) + "\n")
    job = folder / "job.yaml"
    text = TAB_JOB.replace("[0, -150, 0]", frame).replace(", direction_deg: 90", direction)
    job.write_text("path: {roll: minimal_change}  # the roll that Stage D plans these plates with\n" + text + extra)
    return job


def read_rows(path: Path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_allow_uncovered_defaults_to_false_and_round_trips(plate_job):
    job = jobmod.load_job(plate_job)
    assert job.task.allow_uncovered is False
    assert job.to_config().allow_uncovered is False
    assert job.resolved()["task"]["allow_uncovered"] is False
    plate_job.write_text(plate_job.read_text() + "  allow_uncovered: true\n")
    cfg = jobmod.load_job(plate_job).to_config()
    assert cfg.allow_uncovered is True
    assert fc.PlannerConfig.from_text(cfg.to_text()).allow_uncovered is True


def test_allow_uncovered_must_be_a_boolean(plate_job):
    plate_job.write_text(plate_job.read_text() + "  allow_uncovered: maybe\n")
    with pytest.raises(jobmod.JobError, match=r"task.allow_uncovered: expected true or false"):
        jobmod.load_job(plate_job)


def test_overshoot_is_half_the_spray_width_unless_given(plate_job):
    assert jobmod.load_job(plate_job).to_config().spray.overshoot == pytest.approx(0.03)
    plate_job.write_text(plate_job.read_text() + "spray: {width: 0.08}\n")
    assert jobmod.load_job(plate_job).to_config().spray.overshoot == pytest.approx(0.04)
    plate_job.write_text(plate_job.read_text().replace("{width: 0.08}", "{overshoot: 0.0}"))
    cfg = jobmod.load_job(plate_job).to_config()
    assert cfg.spray.overshoot == 0.0
    assert fc.PlannerConfig.from_text(cfg.to_text()).spray.overshoot == 0.0
    plate_job.write_text(plate_job.read_text().replace("{overshoot: 0.0}", "{overshoot: -0.01}"))
    with pytest.raises(jobmod.JobError, match=r"spray.overshoot: must be >= 0"):
        jobmod.load_job(plate_job)


def test_a_tab_between_two_passes_fails_the_plan_and_names_its_cells(run_cli, tmp_path):
    job = write_tab_job(tmp_path)
    done = run_cli("run", job, "--out", tmp_path / "out", cwd=tmp_path)
    assert done.returncode == 3, done.stderr
    assert "(pattern)" in done.stderr
    assert "cells lie farther than" in done.stderr and "(j, k) = (" in done.stderr


def test_allow_uncovered_plans_on_and_marks_the_cells(tmp_path):
    job = jobmod.load_job(write_tab_job(tmp_path, "  allow_uncovered: true\n"))
    mesh = fc.load_mesh(str(job.mesh.file), units=job.mesh.units)
    result = fc.Planner(job.to_config(mesh)).plan(mesh)
    assert result.failed_stage != "pattern", result.reason
    missed = np.asarray(result.pattern_uncovered_cells)
    assert len(missed) == result.pattern_uncovered > 0
    uv = np.asarray(result.cell_uv)[missed]
    assert np.all(uv[:, 1] > 0.30)  # beyond the plate's edge, on the tab
    assert np.allclose(uv[:, 0], 0.09)  # the tab's row, between two passes
    fig = report.plot_uv_grid(job, result)
    marks = [line for line in fig.axes[0].get_lines() if (line.get_label() or "").startswith("uncovered")]
    assert len(marks) == 1 and len(marks[0].get_xdata()) == len(missed)


def test_plate_is_covered_and_every_pass_runs_out_past_both_ends(run_cli, tmp_path):
    job = write_tab_job(tmp_path, "spray: {overshoot: 0.02}\n", shape="plate")
    done = run_cli("run", job, "--out", tmp_path / "out", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    rep = json.loads((tmp_path / "out" / "report.json").read_text())
    assert rep["pattern"]["uncovered_cells"] == 0 and rep["pattern"]["uncovered_jk"] == []
    rows = read_rows(tmp_path / "out" / "waypoints.csv")
    # The overshoot sprays; past it a run-up (spray off) lets the gun come up to speed or slow down.
    off = [r for r in rows if r["off_part"] == "1" and r["spray"] == "1"]
    run_ups = [r for r in rows if r["off_part"] == "1" and r["spray"] == "0"]
    passes = sorted({int(r["pass"]) for r in rows})
    assert len(off) > 0 and len(run_ups) > 0
    for p in passes:
        mine = [i for i, r in enumerate(rows) if int(r["pass"]) == p and r["off_part"] == "1" and r["spray"] == "1"]
        on = [i for i, r in enumerate(rows) if int(r["pass"]) == p and r["off_part"] == "0"]
        assert mine, f"pass {p} has no overshoot"
        # Both ends: the run-out after the pass's last row, the lead-in before it (after the move in).
        assert max(mine) > max(on) and min(mine) < max(on)
        h = np.array([[float(rows[i][c]) for c in ("hx", "hy", "hz")] for i in mine])
        assert np.allclose(h[:, 2], 0.1, atol=1e-6)  # in the plate's plane, past one of its edges
        x, y = h[:, 0] - 0.4, h[:, 1]
        beyond = np.maximum(np.maximum(-x, x - 0.16), np.abs(y) - 0.06)  # m past the nearest edge
        # 2 cm on from where the pass's end node aims: the end cell's centre, or up to 0.4 of a cell inside
        # it toward the pass where the centre had no configuration, so a run-out may end on the edge itself.
        assert np.all(beyond >= -1e-6) and np.all(beyond <= 0.01 + 1e-6)


def near_triangle_plate(folder: Path, length: float, width: float, slant: float, seed: int) -> Path:
    """job.yaml for a plate lying face up in front of the robot whose far edge y = width / 2 - slant * x / length
    crosses every row of cells, irregularly triangulated (Delaunay of the edge points and interior ones
    jittered off a 2 cm grid): each row of cells ends farther in x than the one above it, so the outer row juts past the pass on
    the row above it (lines along u, 4 cm apart on 2 cm cells)."""
    from scipy.spatial import Delaunay

    rng = np.random.default_rng(seed)
    top = lambda x: width / 2 - slant * x / length  # noqa: E731
    xs = np.linspace(0, length, 9)
    edge = [(x, -width / 2) for x in xs] + [(length, y) for y in np.linspace(-width / 2, top(length), 6)[1:]]
    edge += [(x, top(x)) for x in xs[::-1][1:]] + [(0, y) for y in np.linspace(top(0), -width / 2, 6)[1:-1]]
    grid = [(x, y) for x in np.arange(0.015, length - 0.01, 0.02) for y in np.arange(-width / 2 + 0.015, width / 2, 0.02)]
    jittered = [(x + rng.uniform(-0.004, 0.004), y + rng.uniform(-0.004, 0.004)) for x, y in grid]
    inner = [(x, y) for x, y in jittered if y < top(x) - 0.01]
    points = np.array(edge + inner)
    faces = Delaunay(points).simplices
    a, b, c = (points[faces[:, i]] for i in range(3))
    flip = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0] < 0
    faces[flip] = faces[flip][:, [0, 2, 1]]  # normals +z, toward the tool
    lines = [f"v {1000 * x:.4f} {1000 * y:.4f} 0" for x, y in points] + [f"f {i + 1} {j + 1} {k + 1}" for i, j, k in faces]
    (folder / "tab.obj").write_text("\n".join(lines) + "\n")
    job = folder / "job.yaml"
    job.write_text("path: {roll: minimal_change}\n" + TAB_JOB.replace("[0, -150, 0]", f"[0, {-500 * width}, 0]")
                   .replace(", direction_deg: 90", ", direction_deg: 0"))
    return job


def distance_to_passes(points: np.ndarray, result) -> np.ndarray:
    """Per uv point, m: the distance to the nearest on-pass segment of the plan's final waypoints (two
    consecutive spraying waypoints of one pass; a lone one counts as a point), as the issue states coverage."""
    uv, spray, passes = np.asarray(result.wp_uv), np.asarray(result.wp_spray), np.asarray(result.wp_pass)
    on = np.flatnonzero(spray == 1)
    joined = (on + 1 < len(uv)) & (spray[np.minimum(on + 1, len(uv) - 1)] == 1) & (passes[np.minimum(on + 1, len(uv) - 1)] == passes[on])
    a, b = uv[on], np.where(joined[:, None], uv[np.minimum(on + 1, len(uv) - 1)], uv[on])
    ab = b - a
    t = np.clip(np.einsum("pij,ij->pi", points[:, None] - a[None], ab) / np.maximum((ab * ab).sum(1), 1e-30), 0, 1)
    return np.linalg.norm(points[:, None] - (a[None] + t[..., None] * ab[None]), axis=2).min(axis=1)


@pytest.mark.parametrize("length, width, slant, seed", [(0.19, 0.07, 0.056, 16), (0.19, 0.07, 0.0665, 17),
                                                        (0.21, 0.07, 0.0665, 21), (0.21, 0.09, 0.0855, 23)])
def test_a_row_jutting_past_the_last_pass_is_covered_by_the_final_waypoints(tmp_path, length, width, slant, seed):
    # The outer row's last cell lies beyond the overshoot of the pass above it, so the pass runs out farther
    # along its own line, planned to just within the coverage radius; the plan must hold that on the
    # waypoints Stage D aims and extends, not only on Stage C's cell centres.
    job = jobmod.load_job(near_triangle_plate(tmp_path, length, width, slant, seed))
    mesh = fc.load_mesh(str(job.mesh.file), units=job.mesh.units)
    result = fc.Planner(job.to_config(mesh)).plan(mesh)
    assert result.feasible, result.reason
    assert "run out farther than the overshoot" in result.pattern_note
    assert result.pattern_uncovered == 0
    d = distance_to_passes(np.asarray(result.cell_uv), result)
    assert d.max() <= result.pattern_coverage_radius * (1 + 1e-9)
    u, spray = np.asarray(result.wp_uv)[:, 0], np.asarray(result.wp_spray) == 1
    off = np.asarray(result.wp_off_part) == 1
    # Sprayed past the last pass cell by more than the 3 cm overshoot (half the default spray width).
    assert u[off & spray].max() > u[spray & ~off].max() + 0.03 + 1e-6


def test_a_pass_the_timed_spot_never_sprays_fails_the_plan_though_its_waypoints_cover(run_cli, tmp_path):
    # The spike's outer cell is the last pass, one waypoint: the final waypoints cover every cell in uv (a lone
    # one counts as a point), but the timer sprays only between two spraying waypoints, so the spot never
    # passes that cell. The plan is judged on the spot: it fails (exit 3) and names the cell.
    job = write_tab_job(tmp_path, shape="spike")
    done = run_cli("run", job, "--out", tmp_path / "out", cwd=tmp_path)
    assert done.returncode == 3, done.stderr
    assert "(pattern): 1 cells lie farther than" in done.stderr and "timed spray spot" in done.stderr
    job.write_text(job.read_text() + "  allow_uncovered: true\n")
    loaded = jobmod.load_job(job)
    mesh = fc.load_mesh(str(loaded.mesh.file), units=loaded.mesh.units)
    result = fc.Planner(loaded.to_config(mesh)).plan(mesh)
    assert result.feasible, result.reason
    uv = np.asarray(result.cell_uv)
    assert distance_to_passes(uv, result).max() <= result.pattern_coverage_radius  # the waypoint check alone passes
    missed = np.asarray(result.pattern_uncovered_cells)
    assert result.pattern_uncovered == len(missed) == 1
    np.testing.assert_allclose(uv[missed[0]], [0.07, 0.15], atol=1e-9)  # the spike's outer cell
