"""Placement search from a deliberately bad pose, for every bundled surface.

    .venv/bin/python bench/placement.py [--workers 2] [--out bench/results/placement.md]

For each bundled surface, arrangement 1 is spoiled two ways: moved 0.9 m farther from the robot
(along the horizontal line from the base through the part), and turned its back to the robot (yaw
180 deg about the vertical through the part's centre). `place` (the default ranges: the job files
have no `placement:` section) then searches from there on `--workers` threads. Reported: the wall
time, candidates planned and their throughput per core, how many plan end to end, whether
best_job.yaml plans end to end when run again, and the best score beside arrangement 1's score.
"""

import argparse
import dataclasses
import math
import os
import platform
import subprocess
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

import freecover_cpp as fc
from freecover_cpp import examples, placement
from freecover_cpp.job import Pose, load_job


# One bad start per surface (two each would not fit this session's shared machine): two moved away,
# two turned around. Both kinds are in `spoiled`; `--both` runs both for every surface.
STARTS = {"curvy": ("moved 0.9 m away",), "cone": ("turned its back",), "vase": ("moved 0.9 m away",),
          "corner": ("turned its back",)}


def spoiled(job, how: str):
    """arrangement 1 moved 0.9 m away, or turned its back to the robot."""
    pose = job.mesh.pose
    if how == "moved 0.9 m away":
        xy = np.asarray(pose.xyz[:2])
        direction = xy / np.linalg.norm(xy) if np.linalg.norm(xy) > 1e-9 else np.array([1.0, 0.0])
        xyz = (pose.xyz[0] + 0.9 * direction[0], pose.xyz[1] + 0.9 * direction[1], pose.xyz[2])
        new = Pose(xyz=tuple(xyz), rpy_deg=pose.rpy_deg)
    else:
        ctx = placement.load_context(job)
        posed = ctx.mesh.vertices @ pose.matrix()[:3, :3].T + pose.matrix()[:3, 3]
        lo, hi = posed.min(axis=0), posed.max(axis=0)
        turned = placement.Candidate((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2], 180.0, 0)
        new = ctx.pose(turned)
    return dataclasses.replace(job, mesh=dataclasses.replace(job.mesh, pose=new))


def arrangement_row(job):
    """Arrangement 1 scored as the search scores a candidate (the same pose, to 1e-6)."""
    ctx = placement.load_context(job)
    pose = job.mesh.pose.matrix()
    posed = ctx.mesh.vertices @ pose[:3, :3].T + pose[:3, 3]
    lo, hi = posed.min(axis=0), posed.max(axis=0)
    here = placement.Candidate(placement._r((lo[0] + hi[0]) / 2), placement._r((lo[1] + hi[1]) / 2), placement._r(lo[2]), 0.0, 0)
    return placement.evaluate(ctx, here)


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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--only", nargs="*", help="surfaces to run (default: all four)")
    parser.add_argument("--both", action="store_true", help="both bad starts for every surface")
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "placement.md"))
    args = parser.parse_args()
    load_before = os.getloadavg()[0]
    lines = [
        "| surface | start | wall (s) | CPU (s) | CPU / 2 cores (s) | candidates | feasible | cand/s/core | best_job plans | best score | arr. 1 score | best >= arr. 1 |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for example in examples.EXAMPLES:
        if args.only and example.name not in args.only:
            continue
        job = load_job(example.job(1))
        reference = arrangement_row(job)
        ref_score = reference.get("score")
        for how in (("moved 0.9 m away", "turned its back") if args.both else STARTS[example.name]):
            bad = spoiled(job, how)
            with tempfile.TemporaryDirectory() as folder:
                out = Path(folder) / "place"
                start, cpu_start = time.perf_counter(), time.process_time()
                rows = placement.place(bad, out, placement.ThreadEngine(args.workers))
                wall, cpu = time.perf_counter() - start, time.process_time() - cpu_start
                feasible = [r for r in rows if r["outcome"] == "feasible"]
                ok = (out / "best_job.yaml").exists() and replans(out / "best_job.yaml")
            best = feasible[0]["score"] if feasible else None
            better = "yes" if best is not None and ref_score is not None and best >= ref_score - 1e-9 else "no"
            fmt = lambda v: "-" if v is None else f"{v:.3f}"
            lines.append(f"| {example.name} | {how} | {wall:.1f} | {cpu:.1f} | {cpu / args.workers:.1f} | {len(rows)} | "
                         f"{len(feasible)} | {len(rows) / cpu:.2f} | {'yes' if ok else 'no'} | {fmt(best)} | "
                         f"{fmt(ref_score)} | {better} |")
            print(lines[-1], flush=True)
    header = [
        "# Placement search from a bad pose",
        "",
        f"Command: `.venv/bin/python bench/placement.py --workers {args.workers}`. Machine: {machine()}. "
        f"Date: {datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC. Load average before the run: {load_before:.1f}.",
        "",
        "Each row starts `place` (default ranges: x 0.35-0.8 m, y +-0.4 m, the height as given, yaw every",
        "60 deg on a 0.15 x 0.2 m grid, then two rounds of one-axis moves at half steps around the best",
        "three) from arrangement 1 spoiled as named (`--both` runs both spoilings for every surface).",
        "cand/s/core = candidates / CPU seconds (all threads of the process), counting the ones the reach",
        "bound rejects without planning too. On a shared, loaded machine the wall time says little; CPU / 2",
        "cores is what the search takes on 2 idle cores (the candidates are independent and run on both).",
        "The score (higher is better) is the one `place` prints: "
        + ", ".join(f"{w:g} x {k}" for k, w in placement.WEIGHTS.items()) + ".",
        "",
    ]
    Path(args.out).write_text("\n".join(header + lines) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
