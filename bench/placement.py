"""Placement search from a deliberately bad pose, for every bundled surface and corpus shapes.

    .venv/bin/python bench/placement.py [--workers 2] [--only NAME...] [--corpus CASE... [--corpus-start moved]]
        [--out bench/results/placement.md]

For each bundled surface, arrangement 1 is spoiled two ways: moved 0.9 m farther from the robot
(along the horizontal line from the base through the part), and turned its back to the robot (yaw
180 deg about the vertical through the part's centre). Corpus cases (tests/corpus/cases.py, shapes
nobody tuned the search on) are spoiled the same way from their own placement (alternately, or all
one way with --corpus-start). `place` (the default
ranges: the job files have no `placement:` section) then searches from there on `--workers` threads.
Reported: the wall and CPU time, candidates (screened out, planned: through Stage B alone or in full)
and their throughput per core,
how many plan end to end, whether best_job.yaml plans end to end when run again, and the best score
beside arrangement 1's score, and the thread CPU time per candidate by what became of it (rejected
without a plan by the reach bound or the IK screen, planned and infeasible, planned and feasible),
and the planned, infeasible ones by the stage they failed at (PlanResult.failed_stage).
"""

import argparse
import dataclasses
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import freecover_cpp as fc  # noqa: E402
from freecover_cpp import examples, placement  # noqa: E402
from freecover_cpp.job import Pose, load_job  # noqa: E402

# One bad start per bundled surface by default: two moved away, two turned around (`--both`: both each).
STARTS = {"curvy": ("moved 0.9 m away",), "cone": ("turned its back",), "vase": ("moved 0.9 m away",),
          "corner": ("turned its back",)}
HOWS = ("moved 0.9 m away", "turned its back")
CORPUS_STARTS = {"alternate": None, "moved": HOWS[0], "turned": HOWS[1]}


def spoiled(job, how: str):
    """The job's arrangement moved 0.9 m away, or turned its back to the robot."""
    pose = job.mesh.pose
    if how == "moved 0.9 m away":
        xy = np.asarray(pose.xyz[:2])
        direction = xy / np.linalg.norm(xy) if np.linalg.norm(xy) > 1e-9 else np.array([1.0, 0.0])
        xyz = (pose.xyz[0] + 0.9 * direction[0], pose.xyz[1] + 0.9 * direction[1], pose.xyz[2])
        new = Pose(xyz=tuple(xyz), rpy_deg=pose.rpy_deg)
    else:
        ctx = placement.load_context(job)
        lo, hi = _world_box(ctx, pose)
        new = ctx.pose(placement.Candidate((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2], 180.0, 0))
    return dataclasses.replace(job, mesh=dataclasses.replace(job.mesh, pose=new))


def _world_box(ctx, pose):
    posed = ctx.mesh.vertices @ pose.matrix()[:3, :3].T + pose.matrix()[:3, 3]
    return posed.min(axis=0), posed.max(axis=0)


def arrangement_row(job):
    """The job's own arrangement scored as the search scores a candidate (the same pose, to 1e-6)."""
    ctx = placement.load_context(job)
    lo, hi = _world_box(ctx, job.mesh.pose)
    here = placement.Candidate(placement._r((lo[0] + hi[0]) / 2), placement._r((lo[1] + hi[1]) / 2), placement._r(lo[2]), 0.0, 0)
    return placement.evaluate(dataclasses.replace(ctx, screen=None, verdict_only=False), here)


def replans(best_job: Path) -> bool:
    job = load_job(best_job)
    ctx = placement.load_context(job)
    return bool(fc.Planner(job.to_config()).plan(ctx.mesh).feasible)


def machine() -> str:
    model = ""
    for line in subprocess.run(["lscpu"], capture_output=True, text=True).stdout.splitlines():
        if line.startswith("Model name"):
            model = line.split(":", 1)[1].strip()
    return f"{os.cpu_count()} cores, {model or platform.processor()}, Python {platform.python_version()}"


def starts(args, folder: Path):
    """(name, job at its arrangement, how it is spoiled) for every start asked for."""
    out = []
    for example in examples.EXAMPLES:
        if args.only is None or example.name in args.only:
            for how in HOWS if args.both else STARTS[example.name]:
                out.append((example.name, load_job(example.job(1)), how))
    if args.corpus:
        from corpus import cases

        for i, name in enumerate(args.corpus):
            job = load_job(cases.write_case(cases.CASES_BY_NAME[name], folder / name))
            one = CORPUS_STARTS[args.corpus_start] or HOWS[i % 2]
            for how in HOWS if args.both else (one,):
                out.append((name, job, how))
    return out


def search_row(name: str, job, how: str, workers: int, timed: "Timed") -> str:
    ref_score = arrangement_row(job).get("score")
    bad = spoiled(job, how)
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "place"
        placement.evaluate, placement.triage = timed.timed(timed.evaluate), timed.timed(timed.triage)
        start, cpu_start = time.perf_counter(), time.process_time()
        try:
            rows = placement.place(bad, out, placement.ThreadEngine(workers))
        finally:
            wall, cpu = time.perf_counter() - start, time.process_time() - cpu_start
            placement.evaluate, placement.triage = timed.evaluate, timed.triage
        ok = (out / "best_job.yaml").exists() and replans(out / "best_job.yaml")
    feasible = [r for r in rows if r["outcome"] == "feasible"]
    screened = sum(r["stage"] in ("reach", "screen") for r in rows)
    stage_b_only = sum(r["outcome"] == "passed" for r in rows)
    best = feasible[0]["score"] if feasible else None
    better = "yes" if best is not None and ref_score is not None and best >= ref_score - 1e-9 else "no"
    fmt = lambda v: "-" if v is None else f"{v:.3f}"
    return (f"| {name} | {how} | {wall:.1f} | {cpu:.1f} | {cpu / workers:.1f} | {len(rows)} | {screened} | "
            f"{len(rows) - screened} | {stage_b_only} | {timed.full_plans} | {len(feasible)} | {len(rows) / cpu:.2f} | "
            f"{'yes' if ok else 'no'} | "
            f"{fmt(best)} | {fmt(ref_score)} | {better} |")


class Timed:
    """placement.evaluate and placement.triage with the thread CPU time of each call, by what became of
    the candidate ("passed": through Stage B and C alone, not planned in full)."""

    def __init__(self):
        self.cpu = {"screened": [], "passed": [], "infeasible": [], "feasible": []}
        self.failed = {}  # failed_stage of the planned, infeasible candidates: their thread CPU times
        self.full_plans = 0  # evaluate calls past the checks without a plan
        self.evaluate, self.triage = placement.evaluate, placement.triage

    def timed(self, fn):
        def call(ctx, c):
            t0 = time.thread_time()
            row = fn(ctx, c)
            kind = "screened" if row["outcome"] == "unreachable" else row["outcome"]
            cpu = time.thread_time() - t0
            self.cpu[kind].append(cpu)
            self.full_plans += fn is self.evaluate and kind != "screened"
            if kind == "infeasible":
                self.failed.setdefault(row["stage"], []).append(cpu)
            return row
        return call


def cpu_row(name: str, how: str, timed: Timed) -> str:
    """CPU per call by the candidate's fate: rejected without a plan, through Stage B alone (passed), planned and
    infeasible, planned and feasible (a candidate passed, then planned in full, has a call in both)."""
    cells = []
    for kind in ("screened", "passed", "infeasible", "feasible"):
        xs = timed.cpu[kind]
        cells += [str(len(xs)), f"{statistics.median(xs):.3f}" if xs else "-", f"{sum(xs):.1f}"]
    stages = "; ".join(f"{stage or '?'} {len(xs)} ({statistics.median(xs):.2f} s, {sum(xs):.1f} s)"
                       for stage, xs in sorted(timed.failed.items(), key=lambda kv: -sum(kv[1])))
    return f"| {name} | {how} | " + " | ".join(cells) + f" | {stages or '-'} |"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--only", nargs="*", help="bundled surfaces to run (default: all four; none with --only)")
    parser.add_argument("--both", action="store_true", help="both bad starts for every surface")
    parser.add_argument("--corpus", nargs="*", default=[], help="corpus cases too, alternately moved away and turned")
    parser.add_argument("--corpus-start", choices=sorted(CORPUS_STARTS), default="alternate",
                        help="how the corpus cases are spoiled: alternately, or all moved 0.9 m away or turned")
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "placement.md"))
    args = parser.parse_args()
    load_before = os.getloadavg()[0]
    command = " ".join(["bench/placement.py"] + sys.argv[1:])
    search = [
        "| part | start | wall (s) | CPU (s) | CPU / 2 cores (s) | candidates | screened out | planned | Stage B only | "
        "full plans | feasible | cand/s/core | best_job plans | best score | arr. 1 score | best >= arr. 1 |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    profile = [
        "| part | start | rejected unplanned | median CPU (s) | total CPU (s) | Stage B only, passed | median CPU (s) | "
        "total CPU (s) | planned, infeasible | median CPU (s) | "
        "total CPU (s) | planned, feasible | median CPU (s) | total CPU (s) | infeasible by failed stage: count "
        "(median, total CPU) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    with tempfile.TemporaryDirectory() as folder:
        for name, job, how in starts(args, Path(folder)):
            timed = Timed()
            search.append(search_row(name, job, how, args.workers, timed))
            profile.append(cpu_row(name, how, timed))
            print(search[-1], profile[-1], sep="\n", flush=True)
    header = [
        "# Placement search from a bad pose",
        "",
        f"Command: `.venv/bin/python {command}`. Machine: {machine()}. "
        f"Date: {datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC. Load average before the run: {load_before:.1f}, "
        f"after: {os.getloadavg()[0]:.1f}.",
        "",
    ]
    text = header + ["## The search", ""] + search + ["", "## Where the CPU goes, per candidate (thread CPU time)", ""] + profile
    Path(args.out).write_text("\n".join(text) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
