"""Whole plans with collision checking on and off: the bundled examples, every arrangement.

    .venv/bin/python bench/collision_plans.py [--repeats 3]

Each arrangement is planned `--repeats` times with the job as bundled (collision on, the default tool body,
no obstacles) and with `collision.enabled` off; the figure is the median total of r.timings_s (all stages,
the collision world's construction included in Stage B's), and the ratio on / off; the same for the process's
CPU time (less disturbed by other processes on shared cores than the wall time). The outcome columns say
whether both plans end the same way (a collision found only with checking on is the point of it); the size
columns how big each plan is: its waypoints and Stage C's steps routed through G where the direct cells are
not linked (a plan with collisions on may be a bigger plan, not only a slower one to make).
"""

from __future__ import annotations

import argparse
import statistics
import time

import freecover_cpp as fc
from freecover_cpp import examples

ARRANGEMENTS = [f"{e.name}/arr{k}" for e in examples.EXAMPLES for k in examples.ARRANGEMENTS]


def plan(job, mesh, enabled: bool):
    config = job.to_config(mesh)
    collision = config.collision
    collision.enabled = enabled
    config.collision = collision
    t0, c0 = time.perf_counter(), time.process_time()
    result = fc.Planner(config).plan(mesh)
    return time.perf_counter() - t0, result, time.process_time() - c0


def outcome(r) -> str:
    return "feasible" if r.feasible else f"{r.failed_stage}"


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--only", nargs="*", default=ARRANGEMENTS, help="arrangements, e.g. cone/arr1")
    args = parser.parse_args()
    print("| arrangement | off s | on s | on / off | CPU off / on s | CPU on / off | Stage B off / on s | collision check s | "
          "off | on | waypoints off / on | detours off / on |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    ratios, cpu_ratios = [], []
    for spec in args.only:
        job = fc.load_job(examples.example_job(spec))
        mesh = fc.load_mesh(job.mesh.file, units=job.mesh.units)
        runs = {on: [plan(job, mesh, on) for _ in range(args.repeats)] for on in (False, True)}
        t = {on: statistics.median(x[0] for x in runs[on]) for on in runs}
        cpu = {on: statistics.median(x[2] for x in runs[on]) for on in runs}
        last = {on: runs[on][-1][1] for on in runs}
        b = {on: last[on].timings_s.get("feasibility", 0.0) for on in runs}
        ratios.append(t[True] / t[False])
        cpu_ratios.append(cpu[True] / cpu[False])
        print(f"| {spec} | {t[False]:.3f} | {t[True]:.3f} | {t[True] / t[False]:.2f} | {cpu[False]:.3f} / {cpu[True]:.3f} | "
              f"{cpu[True] / cpu[False]:.2f} | {b[False]:.3f} / {b[True]:.3f} | "
              f"{last[True].timings_s.get('collision', 0.0):.3f} | {outcome(last[False])} | {outcome(last[True])} | "
              f"{len(last[False].wp_cell)} / {len(last[True].wp_cell)} | "
              f"{last[False].pattern_detours} / {last[True].pattern_detours} |")
    print(f"\nmedian on / off over {len(ratios)} arrangements: {statistics.median(ratios):.2f}, max {max(ratios):.2f}; "
          f"CPU: median {statistics.median(cpu_ratios):.2f}, max {max(cpu_ratios):.2f}")


if __name__ == "__main__":
    main()
