"""The command line end to end, as a user runs it: `python -m freecover_cpp ...` in a subprocess."""

from __future__ import annotations

import io
import json
import re

import pytest

from conftest import one_error_line
from freecover_cpp.cli import ProgressBar
from freecover_cpp.examples import get_example


def test_examples_lists_the_four_surfaces(run_cli, tmp_path):
    process = run_cli("examples", cwd=tmp_path)
    assert process.returncode == 0
    lines = process.stdout.strip().splitlines()
    assert len(lines) == 4
    for line, (name, faces) in zip(lines, [("curvy", 68), ("cone", 32), ("vase", 3743), ("corner", 9200)]):
        assert line.startswith(f"{name}: ") and f"{faces} faces" in line


def test_bad_job_is_one_line_naming_file_line_and_key(run_cli, plate_job, tmp_path):
    plate_job.write_text(plate_job.read_text().replace("offset: 0.1", "ofset: 0.1"))
    line = one_error_line(run_cli("run", plate_job, cwd=tmp_path))
    assert re.search(r"job.yaml:9: task.ofset: unknown key; did you mean 'offset'\?$", line), line


def test_missing_job_file(run_cli, tmp_path):
    assert "nope.yaml: no such file or directory" in one_error_line(run_cli("check", "nope.yaml", cwd=tmp_path))


def test_missing_mesh_file(run_cli, plate_job, tmp_path):
    (tmp_path / "plate.obj").unlink()
    assert "job.yaml:2: mesh.file: no such file 'plate.obj'" in one_error_line(run_cli("run", plate_job, cwd=tmp_path))


def test_unknown_example(run_cli, tmp_path):
    assert "unknown example 'teapot'" in one_error_line(run_cli("run", "--example", "teapot", cwd=tmp_path))


def test_existing_output_is_refused_before_planning(run_cli, plate_job, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    line = one_error_line(run_cli("run", plate_job, "--out", out, cwd=tmp_path))
    assert "output directory exists; use --force" in line
    assert [p.name for p in out.iterdir()] == ["keep.txt"]


def test_check_prints_the_summary(run_cli, tmp_path):
    process = run_cli("check", "--example", "cone", cwd=tmp_path)
    assert process.returncode == 0, process.stderr
    out = process.stdout
    assert "mesh: cone.stl (cm): 32 faces" in out
    assert "surface: SoR" in out and "robot: panda, 7 joints" in out
    assert re.search(r"estimate: about \d+ cells", out)
    assert not (tmp_path / "out").exists()  # check writes nothing


def test_progress_bar_prints_stage_lines_when_not_a_terminal():
    stream = io.StringIO()
    progress = ProgressBar(stream)
    for stage in ("uv_grid", "feasibility", "feasibility", "path"):
        progress(stage, 0.5)
    progress.close()
    assert stream.getvalue().splitlines() == ["freecover: uv_grid ...", "freecover: feasibility ...", "freecover: path ..."]
    quiet = io.StringIO()
    ProgressBar(quiet, enabled=False)("feasibility", 0.5)
    assert quiet.getvalue() == ""


def test_progress_bar_redraws_in_place_on_a_terminal():
    class Terminal(io.StringIO):
        def isatty(self):
            return True

    stream = Terminal()
    progress = ProgressBar(stream)
    progress("feasibility", 0.0)
    progress("feasibility", 0.5)
    progress.close()
    text = stream.getvalue()
    assert text.count("\r") == 2 and text.endswith("\n") and " 50%" in text


# --- with the real planner -----------------------------------------------------------------------

OUTPUT_FILES = {"report.json", "uv_grid.csv", "waypoints.csv", "trajectory.csv", "uv_grid.png", "path.png",
                "planner_config.txt", "coat.ply", "coat.png"}


@pytest.mark.parametrize("name", ["cone", "curvy", "vase"])  # vase: the README's main job
def test_run_example_plans_and_writes_everything(run_cli, tmp_path, name):
    process = run_cli("run", "--example", name, cwd=tmp_path)
    assert process.returncode == 0, process.stderr
    out = tmp_path / "out" / name  # the default for --example
    assert {p.name for p in out.iterdir()} == OUTPUT_FILES
    report = json.loads((out / "report.json").read_text())
    assert report["feasible"] is True
    assert report["pattern"]["waypoints"] > 0 and report["path"]["exec_time_min"] > 0
    assert report["job"]["surface"]["type"] == get_example(name).surface_type
    assert "outputs: " in process.stdout
    assert "coat: mean " in process.stdout and 0 < report["coat"]["mean_um"]
    assert "freecover: feasibility ..." in process.stderr  # stage lines, stderr is not a terminal


def test_curvy_holds_alpha_on_every_timed_sample(run_cli, tmp_path):
    # curvy has 68 faces, some edges steeper than 2 alpha: alpha is judged against the surface normal
    # interpolated over the faces (a faceted mesh stands for a smooth part), so the timed trajectory
    # keeps it between waypoints too, and the summary says so.
    process = run_cli("run", "--example", "curvy", cwd=tmp_path)
    assert process.returncode == 0, process.stderr
    report = json.loads((tmp_path / "out" / "curvy" / "report.json").read_text())
    assert report["feasible"] is True and report["path"]["max_psi_samples_deg"] <= 10 + 1e-9


def test_the_corner_plans_with_its_wrist_rolled_away_from_the_walls(run_cli, tmp_path):
    # With the default collision model (the builtin Panda's capsules, the tool body, the part) the first
    # posture's wrist housing meets the walls near the rounded corner; Stage B rolls the wrist about the
    # tool axis there, and every timed sample keeps its distance (the planner checks them: exit 0).
    process = run_cli("run", "--example", "corner", cwd=tmp_path)
    assert process.returncode == 0, process.stderr
    report = json.loads((tmp_path / "out" / "corner" / "report.json").read_text())
    assert report["feasible"] is True, report.get("reason")
    assert report["job"]["collision"]["enabled"] is True


def test_same_job_gives_identical_outputs_and_force_replaces(run_cli, tmp_path):
    first, second = tmp_path / "a", tmp_path / "b"
    assert run_cli("run", "--example", "cone", "--out", first, "--quiet", cwd=tmp_path).returncode == 0
    process = run_cli("run", "--example", "cone", "--out", second, "--quiet", cwd=tmp_path)
    assert process.returncode == 0 and process.stdout == ""
    for name in OUTPUT_FILES - {"report.json"}:
        assert (first / name).read_bytes() == (second / name).read_bytes(), name
    reports = [json.loads((d / "report.json").read_text()) for d in (first, second)]
    for report in reports:
        report.pop("timings_s")  # the only values that differ between runs
        report["job"].pop("output")
    assert reports[0] == reports[1]
    (second / "extra.txt").write_text("old")
    assert run_cli("run", "--example", "cone", "--out", second, "--force", "--quiet", cwd=tmp_path).returncode == 0
    assert {p.name for p in second.iterdir()} == OUTPUT_FILES


def test_part_out_of_reach_is_infeasible_with_exit_3(run_cli, tmp_path):
    example = get_example("cone")
    text = example.job(1).read_text()
    text = text.replace(f"file: {example.mesh_file}", f"file: {example.directory / example.mesh_file}")
    text = re.sub(r"pose: \{xyz: \[[^]]*\]", "pose: {xyz: [2.15, 0, 0.1]", text)  # 1.5 m beyond arrangement 1
    job = tmp_path / "far.yaml"
    job.write_text(text)
    process = run_cli("run", job, "--out", tmp_path / "far", cwd=tmp_path)
    assert process.returncode == 3, process.stderr
    assert "infeasible (feasibility)" in process.stderr and "Traceback" not in process.stderr
    report = json.loads((tmp_path / "far" / "report.json").read_text())
    assert report["feasible"] is False and report["reason"] and report["failed_stage"] == "feasibility"
    assert {p.name for p in (tmp_path / "far").iterdir()} == {"report.json", "uv_grid.csv", "uv_grid.png", "planner_config.txt"}
