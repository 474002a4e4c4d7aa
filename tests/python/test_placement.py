"""Placement search (`place`) and batches (`batch`): the search space, the pose of a candidate, the
reach bound, the outputs, resuming, and the same bytes from threads and from Ray."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

import freecover_cpp as fc
from freecover_cpp import examples, placement
from freecover_cpp.job import JobError, load_job

CONE = Path(fc.__file__).parent / "examples_data" / "cone"
# The bundled cone (32 faces, plans in a fraction of a second) moved 0.9 m out of reach, with a small
# search around where its bounding box centre was (x = 0.5 m).
PLACEMENT = "placement: {x: [0.45, 0.55], y: [0, 0], yaw_deg: [0, 0], step: [0.05, 0.05, 0.1, 90]}\n"
AT = "xyz: [0.65, 0, 0.005]"


def cone_job(folder: Path, name: str = "job.yaml", xyz: str = AT, extra: str = "") -> Path:
    """The cone's job in folder (its mesh beside it), with the mesh pose's xyz replaced."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "cone.stl").write_bytes((CONE / "cone.stl").read_bytes())
    text = (CONE / "job.yaml").read_text()
    assert AT in text
    job = folder / name
    job.write_text(text.replace(AT, xyz) + extra)
    return job


FAR = "xyz: [1.55, 0, 0.005]"


@pytest.fixture
def far_cone(tmp_path: Path) -> Path:
    return cone_job(tmp_path / "cone", xyz=FAR, extra=PLACEMENT)


# The whole search of the far cone (`place --workers 2`), run once for the tests that read one: under
# pytest-xdist their group keeps them on one worker.
WHOLE_SEARCH = pytest.mark.xdist_group("test_placement_whole_search")


@pytest.fixture(scope="module")
def placed(run_cli, tmp_path_factory):
    """(job, out, process) of that search; job is the far cone's job file, out its output folder."""
    folder = tmp_path_factory.mktemp("placed")
    job = cone_job(folder / "cone", xyz=FAR, extra=PLACEMENT)
    out = folder / "placed"
    return job, out, run_cli("place", job, "--out", out, "--workers", "2", cwd=folder)


def rows_of(path: Path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_placement_keys_are_checked_naming_the_key(plate_job):
    base = plate_job.read_text()
    for section, message in [
        ("placement:\n  x: [0.8, 0.3]\n", "placement.x: expected [low, high] with low <= high"),
        ("placement:\n  z: [0, 0.2]\n  heights: [0.1]\n", "placement.heights: give either placement.z"),
        ("placement:\n  step: [0.1, 0.1, 0, 15]\n", "placement.step: steps must be > 0"),
        ("placement:\n  yaw: [0, 90]\n", "placement.yaw: unknown key; did you mean 'yaw_deg'?"),
    ]:
        plate_job.write_text(base + section)
        with pytest.raises(JobError, match=message.replace("?", r"\?").replace("[", r"\[")):
            load_job(plate_job)
    plate_job.write_text(base + "placement:\n  heights: [0.0, 0.1]\n  yaw_deg: [-45, 45]\n")
    spec = load_job(plate_job).placement
    assert spec.heights == (0.0, 0.1) and spec.yaw_deg == (-45.0, 45.0) and spec.x is None


def test_coarse_grid_covers_the_ranges_once_and_neighbours_stay_inside():
    space = placement.SearchSpace(x=(0.3, 0.5), y=(-0.1, 0.1), z=(0.0, 0.2), heights=(), yaw_deg=(-180, 180),
                                  step=(0.1, 0.1, 0.1, 90))
    grid = space.coarse()
    assert len(grid) == 4 * 3 * 3 * 3  # yaw -180, -90, 0, 90 (180 is -180 again); z, x, y three each
    assert len({c.key for c in grid}) == len(grid)
    assert sorted({c.yaw_deg for c in grid}) == [-180.0, -90.0, 0.0, 90.0]
    corner = placement.Candidate(0.3, -0.1, 0.0, 0.0, 0)
    near = space.neighbours(corner, 1)
    assert near and all(space.contains(c) for c in near)
    assert {c.x for c in near} == {0.3, 0.35} and {c.yaw_deg for c in near} == {-45.0, 0.0, 45.0}
    assert len(near) == 5  # x, y and z one way (the others leave the ranges), yaw both ways
    assert all(sum(a != b for a, b in zip(n.key, corner.key)) == 1 for n in near)  # one axis at a time


def test_a_candidate_puts_the_part_centre_and_bottom_where_it_says(plate_job, plate_mesh):
    plate_job.write_text(plate_job.read_text().replace("rpy_deg: [0, 0, 0]}\nsurface", "rpy_deg: [0, 20, 0]}\nsurface"))
    ctx = placement.SearchContext(load_job(plate_job), placement.MeshArrays(plate_mesh.vertices, plate_mesh.faces))
    tilted = ctx.job.mesh.pose.matrix()[:3, :3] @ [1.0, 0.0, 0.0]  # the plate's normal, pitched 20 deg
    for c in [placement.Candidate(0.55, -0.05, 0.12, 0.0, 0), placement.Candidate(0.45, 0.1, 0.0, 90.0, 0)]:
        pose = ctx.pose(c).matrix()
        world = plate_mesh.vertices @ pose[:3, :3].T + pose[:3, 3]
        lo, hi = world.min(axis=0), world.max(axis=0)
        assert np.allclose([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2]], [c.x, c.y, c.z], atol=2e-6)
        yaw = np.radians(c.yaw_deg)  # the normal turns about the vertical only: its tilt stays
        turned = [np.cos(yaw) * tilted[0] - np.sin(yaw) * tilted[1], np.sin(yaw) * tilted[0] + np.cos(yaw) * tilted[1], tilted[2]]
        assert np.allclose(pose[:3, :3] @ [1.0, 0.0, 0.0], turned, atol=1e-6)


def test_reach_bound_holds_every_tcp_and_is_not_loose():
    robot = fc.RobotModel.builtin("panda")
    centre, radius = placement.reach_bound(robot, (0, 0, 0.1))
    rng = np.random.default_rng(3)
    lower, upper = np.asarray(robot.limits.lower), np.asarray(robot.limits.upper)
    tool = np.eye(4)
    tool[2, 3] = 0.1
    far = max(np.linalg.norm((np.asarray(robot.fk(rng.uniform(lower, upper))) @ tool)[:3, 3] - centre)
              for _ in range(2000))
    assert far <= radius
    assert radius < 1.2 * far  # a bound this loose would let hopeless candidates through


@WHOLE_SEARCH
def test_place_finds_a_placement_that_run_plans(run_cli, placed, tmp_path):
    _, out, process = placed
    assert process.returncode == 0, process.stderr
    assert "score " in process.stdout and "-exec_time_min" in process.stdout
    rows = rows_of(out / "placements.csv")
    assert list(rows[0])[:7] == ["x", "y", "z", "yaw_deg", "outcome", "stage", "score"]
    feasible = [r for r in rows if r["outcome"] == "feasible"]
    assert feasible and rows[0]["outcome"] == "feasible"
    scores = [float(r["score"]) for r in feasible]
    assert scores == sorted(scores, reverse=True)
    assert {r["level"] for r in rows} >= {"0", "1"}  # refined around the best of the coarse grid
    assert all(r["outcome"] != "feasible" for r in rows[len(feasible):])
    assert (out / "placement.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    best = load_job(out / "best_job.yaml")
    assert best.placement is None and best.output == (out / "best").resolve()
    run = run_cli("run", out / "best_job.yaml", "--quiet", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    report = json.loads((out / "best" / "report.json").read_text())
    assert report["feasible"] and abs(report["path"]["exec_time_min"] - float(rows[0]["exec_time_min"])) < 1e-5


def test_place_out_of_reach_everywhere_is_exit_3(run_cli, far_cone, tmp_path):
    far_cone.write_text(far_cone.read_text().replace("x: [0.45, 0.55]", "x: [1.6, 1.8]"))
    process = run_cli("place", far_cone, "--out", tmp_path / "p", cwd=tmp_path)
    assert process.returncode == 3, process.stderr
    rows = rows_of(tmp_path / "p" / "placements.csv")
    assert rows and all(r["outcome"] == "unreachable" and r["stage"] == "reach" for r in rows)
    assert not (tmp_path / "p" / "best_job.yaml").exists()


@WHOLE_SEARCH
def test_interrupted_place_resumes_to_the_same_bytes(run_cli, placed, tmp_path):
    far_cone, whole, process = placed
    assert process.returncode == 0, process.stderr
    out = tmp_path / "resumed"
    stopped = run_cli("place", far_cone, "--out", out, "--quiet", "--max-candidates", "4", cwd=tmp_path)
    assert stopped.returncode == 130 and "rerun to go on" in stopped.stderr
    assert not out.exists()
    journal = placement.staging_dir(out) / placement.JOURNAL
    assert len({line for line in map(_journal_key, journal.read_text().splitlines()[1:])}) == 4
    resumed = run_cli("place", far_cone, "--out", out, cwd=tmp_path)
    assert resumed.returncode == 0, resumed.stderr
    assert "resuming: 4 candidates" in resumed.stdout
    assert (out / "placements.csv").read_bytes() == (whole / "placements.csv").read_bytes()
    lines = (out / placement.JOURNAL).read_text().splitlines()
    assert len({_journal_key(line) for line in lines[1:]}) == len(rows_of(whole / "placements.csv"))
    assert len(lines) == len((whole / placement.JOURNAL).read_text().splitlines())  # none planned twice


def _journal_key(line: str):
    """The candidate of a journal line."""
    return placement._candidate(json.loads(line)).key


@pytest.fixture(scope="module")
def local_ray():
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


@WHOLE_SEARCH
def test_ray_ranking_equals_the_local_one_byte_for_byte(local_ray, placed, tmp_path):
    far_cone, threads, process = placed  # the local ranking: two threads
    assert process.returncode == 0, process.stderr
    placement.place(load_job(far_cone), tmp_path / "ray", placement.RayEngine("auto"))
    local = (threads / "placements.csv").read_bytes()
    assert local.count(b"\n") > 6
    assert (tmp_path / "ray" / "placements.csv").read_bytes() == local


def batch_dir(tmp_path: Path) -> Path:
    """A folder with the cone's job and a copy moved out of reach."""
    folder = tmp_path / "jobs"
    cone_job(folder)
    cone_job(folder, "far.yaml", xyz="xyz: [1.55, 0, 0.005]")
    return folder


def test_batch_plans_each_job_and_writes_a_summary(run_cli, tmp_path):
    folder = batch_dir(tmp_path)
    out = tmp_path / "batch"
    process = run_cli("batch", folder, "--out", out, "--quiet", cwd=tmp_path)
    assert process.returncode == 3, process.stderr
    assert "far.yaml (feasibility)" in process.stderr
    summary = {r["out"]: r for r in rows_of(out / "summary.csv")}
    assert summary["far"]["outcome"] == "infeasible" and summary["jobs"]["outcome"] == "feasible"
    assert json.loads((out / "jobs" / "report.json").read_text())["feasible"]
    assert not json.loads((out / "far" / "report.json").read_text())["feasible"]
    alone = run_cli("batch", folder / "job.yaml", "--out", tmp_path / "one", "--quiet", cwd=tmp_path)
    assert alone.returncode == 0, alone.stderr


def test_batch_with_a_bad_job_names_it_and_writes_nothing(run_cli, tmp_path):
    folder = batch_dir(tmp_path)
    text = (folder / "job.yaml").read_text()
    assert "offset: 0.10" in text
    (folder / "broken.yaml").write_text(text.replace("offset: 0.10", "offset: -1"))
    process = run_cli("batch", folder, "--out", tmp_path / "batch", cwd=tmp_path)
    assert process.returncode == 2
    assert "broken.yaml" in process.stderr and "task.offset" in process.stderr and "Traceback" not in process.stderr
    assert not (tmp_path / "batch").exists()


def test_interrupted_batch_resumes_with_the_jobs_left(run_cli, tmp_path):
    folder = batch_dir(tmp_path)
    out = tmp_path / "batch"
    stopped = run_cli("batch", folder, "--out", out, "--max-jobs", "1", "--quiet", cwd=tmp_path)
    assert stopped.returncode == 130
    first = sorted(p.name for p in out.iterdir() if p.is_dir())
    assert len(first) == 1
    stamp = (out / first[0] / "report.json").stat().st_mtime_ns
    assert run_cli("batch", folder, "--out", out, "--quiet", cwd=tmp_path).returncode == 3
    assert (out / first[0] / "report.json").stat().st_mtime_ns == stamp  # not planned again
    assert [r["out"] for r in rows_of(out / "summary.csv")] == ["far", "jobs"]


def test_batch_place_searches_each_job(run_cli, far_cone, tmp_path):
    out = tmp_path / "batch"
    process = run_cli("batch", far_cone, "--place", "--out", out, "--quiet", cwd=tmp_path)
    assert process.returncode == 0, process.stderr
    (row,) = rows_of(out / "summary.csv")
    assert row["outcome"] == "feasible" and int(row["feasible_candidates"]) > 0 and row["best_score"]
    assert (out / "cone" / "best_job.yaml").is_file() and (out / "cone" / "placements.csv").is_file()


# A cone search wide enough that its rounds have more candidates that pass than they plan in full.
WIDE = placement.SearchSpace(x=(0.4, 0.6), y=(-0.1, 0.1), z=None, heights=(0.005,), yaw_deg=(-90, 90),
                             step=(0.1, 0.1, 0.1, 90))


def test_a_round_plans_its_best_ranked_candidates_and_finds_the_exhaustive_best(monkeypatch, tmp_path):
    ctx = placement.load_context(load_job(cone_job(tmp_path / "cone", xyz=FAR)))
    engine = placement.ThreadEngine(2)
    ranked, plans = placement.search(ctx, WIDE, engine), {0: placement.COARSE_PLANS, 1: placement.RANKED_PLANS}
    monkeypatch.setattr(placement, "COARSE_PLANS", 10**6)  # every candidate that passes planned in full
    monkeypatch.setattr(placement, "RANKED_PLANS", 10**6)
    exhaustive = placement.search(ctx, WIDE, engine)
    passed = [r for r in ranked if r["outcome"] == "passed"]
    assert passed, "every candidate was planned in full: the ranking saved nothing"
    assert not any(r["outcome"] == "passed" for r in exhaustive)
    for level in {r["level"] for r in ranked}:  # at most so many full plans a round
        assert sum(r["level"] == level and r["outcome"] in ("feasible", "infeasible") and r.get("estimate") is not None
                   for r in ranked) <= plans[min(level, 1)]
    full = {placement._candidate(r).key: r for r in exhaustive}
    for r in passed:  # the plan up to its timing says yes where the full plan does
        assert full[placement._candidate(r).key]["stage"] not in ("feasibility", "pattern", "reach", "screen")
    assert ranked[0]["outcome"] == "feasible"
    assert placement._candidate(ranked[0]).key == placement._candidate(exhaustive[0]).key
    assert ranked[0]["score"] == exhaustive[0]["score"]


def test_triage_says_no_where_the_full_plan_does_with_the_same_row():
    ctx = placement.load_context(load_job(next(e for e in examples.EXAMPLES if e.name == "cone").job(1)))
    no = yes = 0
    for c in WIDE.coarse():
        quick, full = placement.triage(ctx, c), placement.evaluate(ctx, c)
        if quick["outcome"] == "passed":
            yes += 1
            assert full["stage"] not in ("feasibility", "pattern", "reach", "screen"), c
        else:
            no += quick["outcome"] == "infeasible"
            assert quick == full, c
    assert yes and no, (yes, no)  # both verdicts compared
