"""The output directory: atomic replacement, what is written for each outcome, CSV and JSON formats."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from freecover_cpp import outputs, report
from freecover_cpp.job import load_job
from freecover_cpp.outputs import OutputExistsError, write_outputs

ALL_FILES = {"report.json", "uv_grid.csv", "waypoints.csv", "trajectory.csv", "uv_grid.png", "path.png"}


@pytest.fixture
def plan(plate_job, plate_mesh, plate_robot, make_result):
    """(job, mesh, robot, feasible result) for write_outputs."""
    return load_job(plate_job), plate_mesh, plate_robot, make_result()


def listing(folder):
    return {p.name for p in folder.iterdir()}


def test_feasible_plan_writes_every_file(tmp_path, plan):
    out = write_outputs(tmp_path / "out", *plan)
    assert listing(out) == ALL_FILES
    assert listing(tmp_path) == {"out", "job.yaml", "plate.obj"}  # no staging directory left behind


def test_plan_infeasible_at_feasibility_writes_only_its_stage(tmp_path, plate_job, plate_mesh, plate_robot, make_result):
    result = make_result("feasibility")
    out = write_outputs(tmp_path / "out", load_job(plate_job), plate_mesh, plate_robot, result)
    assert listing(out) == {"report.json", "uv_grid.csv", "uv_grid.png"}
    data = json.loads((out / "report.json").read_text())
    assert data["feasible"] is False and data["failed_stage"] == "feasibility"
    assert data["reason"] == result.reason
    assert data["pattern"] is None and data["path"] is None
    assert data["grid"]["cell_status"] == {"connected": 150 - 8, "unreached": 8}
    # The regions name their cells by (j, k), with a kind and its evidence (INTERFACES.md).
    (region,) = data["infeasible_regions"]
    assert region["kind"] == "no_configuration_within_alpha" and region["evidence"]["ik_seeds_per_cell_min"] == 16
    jk = result.cell_jk[result.infeasible_regions[0]["cells"]]
    assert region["cells"] == jk.tolist() and all(j >= 8 and k >= 11 for j, k in region["cells"])


def test_not_connected_region_names_its_blocking_pair_and_what_blocks(tmp_path, plate_job, plate_mesh, plate_robot,
                                                                      make_result):
    # Stage B gives the blocking pair as flat cell indices and the joint as its index; report.json names
    # the cells by [j, k] like the region's cells, with their centres, and the joint by its name (or the
    # constraint the straight motion fails).
    result = make_result("feasibility")
    result.infeasible_regions = [{
        "cells": [148, 149], "kind": "not_connected", "reason": "2 cells cut off",
        "evidence": {"cell_a": 133.0, "cell_b": 148.0, "joint": 4.0, "joint_move_rad": 2.9,
                     "max_joint_step_rad": 0.35, "blocking": "panda_joint5 would move 2.9 rad"},
        "uv_min": np.array([0.18, 0.26]), "uv_max": np.array([0.2, 0.3]), "cause": "none",
    }, {
        "cells": [14], "kind": "not_connected", "reason": "1 cell cut off", "cause": "outside_grid",
        "evidence": {"cell_a": 13.0, "cell_b": 14.0, "at_fraction": 0.5, "joint_move_rad": 0.1,
                     "max_joint_step_rad": 0.35, "blocking": "the straight joint motion fails the task check"},
        "uv_min": np.array([0.0, 0.28]), "uv_max": np.array([0.02, 0.3]),
    }]
    out = write_outputs(tmp_path / "out", load_job(plate_job), plate_mesh, plate_robot, result)
    region, other = json.loads((out / "report.json").read_text())["infeasible_regions"]
    assert other["evidence"]["constraint"] == "outside_grid" and "joint_name" not in other["evidence"]
    evidence = region["evidence"]
    assert evidence["cell_a"] == result.cell_jk[133].tolist() and evidence["cell_b"] == result.cell_jk[148].tolist()
    assert evidence["cell_b"] in region["cells"]
    np.testing.assert_allclose(evidence["cell_a_xyz"], result.cell_points[133])
    assert evidence["joint"] == 4 and evidence["joint_name"] == plate_robot.joint_names[4]
    assert evidence["joint_move_rad"] == 2.9 and evidence["blocking"].startswith("panda_joint5")


def test_existing_directory_is_kept_without_force(tmp_path, plan):
    out = tmp_path / "out"
    out.mkdir()
    (out / "mine.txt").write_text("keep me")
    with pytest.raises(OutputExistsError, match="use --force"):
        write_outputs(out, *plan)
    assert listing(out) == {"mine.txt"}
    assert listing(tmp_path) == {"out", "job.yaml", "plate.obj"}


def test_force_replaces_the_old_directory_whole(tmp_path, plan):
    out = tmp_path / "out"
    out.mkdir()
    (out / "stale.csv").write_text("old")
    write_outputs(out, *plan, force=True)
    assert listing(out) == ALL_FILES
    assert listing(tmp_path) == {"out", "job.yaml", "plate.obj"}


@pytest.mark.parametrize("failure", [RuntimeError("disk full"), KeyboardInterrupt()])
def test_crash_mid_write_leaves_the_old_outputs_and_no_temp_dir(tmp_path, plan, monkeypatch, failure):
    out = tmp_path / "out"
    out.mkdir()
    (out / "report.json").write_text('{"old": true}')

    def broken_writer(*args, **kwargs):
        raise failure

    monkeypatch.setattr(outputs, "write_trajectory_csv", broken_writer)
    with pytest.raises(type(failure)):
        write_outputs(out, *plan, force=True)
    assert listing(out) == {"report.json"}
    assert (out / "report.json").read_text() == '{"old": true}'
    assert listing(tmp_path) == {"out", "job.yaml", "plate.obj"}


def test_crash_on_first_run_leaves_no_directory(tmp_path, plan, monkeypatch):
    def broken_figure(*args):
        raise RuntimeError("matplotlib broke")

    monkeypatch.setattr(report, "save_path", broken_figure)
    with pytest.raises(RuntimeError):
        write_outputs(tmp_path / "out", *plan)
    assert listing(tmp_path) == {"job.yaml", "plate.obj"}


def test_csv_headers(tmp_path, plan):
    out = write_outputs(tmp_path / "out", *plan, figures=False)
    first_line = {name: (out / name).read_text().splitlines()[0] for name in ("uv_grid.csv", "waypoints.csv", "trajectory.csv")}
    assert first_line["uv_grid.csv"] == "j,k,u,v,x,y,z,nx,ny,nz,component"
    joints = ",".join(f"q{i}" for i in range(1, 8))
    assert first_line["waypoints.csv"] == (
        "i,pass,spray,u,v,hx,hy,hz,bx,by,bz,px,py,pz,qw,qx,qy,qz,psi_deg,off_part," + joints)
    assert first_line["trajectory.csv"] == "t,spray," + joints + "," + ",".join(f"dq{i}" for i in range(1, 8))


def test_csv_values_round_trip(tmp_path, plan):
    job, mesh, robot, result = plan
    out = write_outputs(tmp_path / "out", *plan, figures=False)
    grid = np.loadtxt(out / "uv_grid.csv", delimiter=",", skiprows=1)
    assert grid.shape == (150, 11)
    np.testing.assert_array_equal(grid[:, :2], result.cell_jk)
    np.testing.assert_allclose(grid[:, 4:7], result.cell_points, rtol=1e-9)
    np.testing.assert_array_equal(grid[:, 10], result.cell_component)
    wp = np.loadtxt(out / "waypoints.csv", delimiter=",", skiprows=1)
    assert wp.shape == (len(result.wp_cell), 20 + 7)
    np.testing.assert_array_equal(wp[:, 0], np.arange(len(result.wp_cell)))
    np.testing.assert_array_equal(wp[:, 1], result.wp_pass)
    np.testing.assert_array_equal(wp[:, 2], result.wp_spray)
    np.testing.assert_allclose(wp[:, 11:14], result.poses[:, :3, 3], rtol=1e-9)
    rotations = Rotation.from_quat(wp[:, [15, 16, 17, 14]]).as_matrix()  # file has w first
    np.testing.assert_allclose(rotations, result.poses[:, :3, :3], atol=1e-8)
    assert np.all(wp[:, 14] >= 0)
    np.testing.assert_allclose(wp[:, 18], np.degrees(result.psi), rtol=1e-9)
    np.testing.assert_array_equal(wp[:, 19], result.wp_off_part)
    traj = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(traj[:, 0], result.traj_time, rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(traj[:, 1], result.traj_spray)


def test_same_data_gives_byte_identical_files(tmp_path, plan):
    first = write_outputs(tmp_path / "a", *plan)
    second = write_outputs(tmp_path / "b", *plan)
    for name in ALL_FILES:
        assert (first / name).read_bytes() == (second / name).read_bytes(), name


def test_report_json_content(tmp_path, plan):
    job, mesh, robot, result = plan
    out = write_outputs(tmp_path / "out", *plan, figures=False)
    text = (out / "report.json").read_text()
    data = json.loads(text)
    assert text == json.dumps(data, sort_keys=True, indent=2) + "\n"  # sorted keys, stable layout
    assert data["feasible"] is True and data["reason"] == ""
    assert data["timings_s"] == result.timings_s
    assert data["grid"]["cells"] == 150
    assert (data["grid"]["du"], data["grid"]["dv"], data["grid"]["components"]) == (0.02, 0.02, 2)
    assert data["pattern"]["kind"] == "raster" and data["pattern"]["spacing"] == 0.04
    assert data["pattern"]["direction_deg"] == pytest.approx(90.0)
    assert (data["pattern"]["waypoints"], data["pattern"]["passes"]) == (75, 5)
    for key, value in result.metrics.items():
        assert data["path"][key] == value
    assert (data["path"]["singularities_found"], data["path"]["singularities_fixed"]) == (1, 1)
    assert data["path"]["slowdowns"] == result.slowdowns
    assert data["path"]["spot_speed"] == {"target_m_s": job.task.speed, "within_5pct_on_pass": 0.97,
                                          "min_on_pass_m_s": 0.05, "slowdowns": result.slowdowns}
    assert {k: data["robot"][k] for k in ("name", "dof", "joint_names")} == {"name": "panda", "dof": 7,
                                                                           "joint_names": robot.joint_names}
    assert data["robot"]["limits"]["jerk"] == robot.limits.jerk and data["robot"]["limit_warnings"] == []
    assert set(data["versions"]) == {"freecover", "numpy", "trimesh", "python"}
    assert data["job"] == job.resolved()
    assert data["mesh"]["faces"] == 2


def test_non_finite_values_become_null(tmp_path):
    outputs.write_json(tmp_path / "r.json", {"a": float("nan"), "b": np.float64(np.inf), "c": np.int64(3)})
    assert json.loads((tmp_path / "r.json").read_text()) == {"a": None, "b": None, "c": 3}
