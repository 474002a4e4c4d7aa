"""The timing stage on the bundled examples: spray-spot speed, tilt on the timed samples, run time.

    .venv/bin/python bench/timing_examples.py [--repeats 3] [--json FILE]

Each arrangement is planned `--repeats` times; the C++ times are medians of r.timings_s (wall: the
timing stage, and the whole plan) and of the plan's thread CPU time (the timing stage's CPU share
is the plan's CPU time times its share of the wall time). The spot figures are measured here, independently of the planner's own:
the ray from each sample's TCP along its tool axis is cast on the world mesh with trimesh, and the
spot speed is the spot's travel between samples over the period. "pass" rows use the trajectory's
spray flags when the build has them (else every sample counts). Figures: within_5pct = share of the
spot's path length within +-5 % of task.speed over the steps between two painted samples (spraying, the
axis on the part; "planner" is the planner's own figure over the same steps); min = lowest spot speed
with the start from rest and the final stop left out; tilt = largest angle between the tool axis and the
face normal it hits, over the painted samples and (in brackets) over the samples that meet the part with
the spray off (no paint); smoothing = nodes held at Stage B's, or why it was refused.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time

import numpy as np
import trimesh

import freecover_cpp as fc
from freecover_cpp import examples

ARRANGEMENTS = [f"{e.name}/arr{k}" for e in examples.EXAMPLES for k in examples.ARRANGEMENTS]


def spot_figures(job, mesh, config, r) -> dict:
    """Spot speed and tilt measured from the samples by ray casting."""
    pose = job.mesh.pose.matrix()
    world = trimesh.Trimesh(np.asarray(mesh.vertices) @ pose[:3, :3].T + pose[:3, 3], np.asarray(mesh.faces),
                            process=False)
    robot, tool = config.robot, np.asarray(config.tool)
    tcp = np.array([robot.fk(q) @ tool for q in np.asarray(r.traj_q)])
    origins, axes = tcp[:, :3, 3], tcp[:, :3, 2]
    locations, rays, faces = world.ray.intersects_location(origins, axes, multiple_hits=False)
    spot = np.full((len(tcp), 3), np.nan)
    spot[rays] = locations
    tilt = np.full(len(tcp), np.nan)
    normals = r.normal_sign * world.face_normals[faces]
    tilt[rays] = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", axes[rays], -normals), -1, 1)))
    t = np.asarray(r.traj_time)
    step = np.linalg.norm(np.diff(spot, axis=0), axis=1)
    speed = step / np.diff(t)
    spray = np.asarray(getattr(r, "traj_spray", np.ones(len(t), dtype=int)))
    on = (spray[1:] == 1) & (spray[:-1] == 1) & np.isfinite(speed)
    v = job.task.speed
    fast = np.flatnonzero(np.isfinite(speed) & (speed >= 0.95 * v))
    inner = np.zeros_like(on)
    if len(fast):
        inner[fast[0]:fast[-1] + 1] = True
    within = np.abs(speed - v) <= 0.05 * v
    return {
        "within_5pct": float(step[on & within].sum() / step[on].sum()) if step[on].sum() > 0 else math.nan,
        "min_cm_s": float(100 * speed[on & inner].min()) if (on & inner).any() else math.nan,
        "max_tilt_deg": float(np.nanmax(tilt[spray == 1], initial=math.nan)),
        "max_tilt_spray_off_deg": float(np.nanmax(tilt[spray == 0], initial=math.nan)),
        "missed": int(np.count_nonzero(~np.isfinite(spot[:, 0]))),
    }


def measure(spec: str, repeats: int) -> dict:
    job = fc.load_job(examples.example_job(spec))
    mesh = fc.load_mesh(job.mesh.file, units=job.mesh.units)
    config = job.to_config(mesh)
    timing, total, cpu, r = [], [], [], None
    for _ in range(repeats):
        start = time.thread_time()  # the plan runs in this thread (GIL released): its CPU time
        r = fc.Planner(config).plan(mesh)
        cpu.append(time.thread_time() - start)
        timing.append(r.timings_s.get("timing", math.nan))
        total.append(sum(r.timings_s.values()))
    row = {"arrangement": spec, "feasible": bool(r.feasible), "failed_stage": r.failed_stage, "reason": r.reason,
           "timing_ms": 1e3 * statistics.median(timing), "plan_ms": 1e3 * statistics.median(total),
           "plan_cpu_ms": 1e3 * statistics.median(cpu),
           "timing_cpu_ms": 1e3 * statistics.median(c * t / w for c, t, w in zip(cpu, timing, total)),
           "samples": len(r.traj_time), "exec_s": float(r.traj_time[-1]) if len(r.traj_time) else math.nan}
    if len(r.traj_time):
        row.update(spot_figures(job, mesh, config, r))
        metrics = dict(r.metrics)
        row["planner_within_5pct"] = metrics.get("spot_within_5pct_on_pass", math.nan)
        row["smoothing"] = (f"refused ({r.path_smoothing_refused[:40]})" if r.path_smoothing_refused
                            else f"{r.path_smoothing_held} held")
        row["slowdowns"] = [f"{s['from_waypoint']}-{s['to_waypoint']} {100 * s['speed']:.1f} cm/s {s['limit']}"
                            for s in r.slowdowns]
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", help="also write the rows to this file")
    parser.add_argument("arrangements", nargs="*", default=ARRANGEMENTS)
    args = parser.parse_args()
    rows = []
    print("| arrangement | outcome | within +-5 % | planner | smoothing | min cm/s | max tilt deg (spray off) | exec s "
          "| timing ms (CPU) | plan ms (CPU) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for spec in args.arrangements:
        row = measure(spec, args.repeats)
        rows.append(row)
        outcome = "feasible" if row["feasible"] else f"{row['failed_stage']}: {row['reason'][:70]}"
        print(f"| {spec} | {outcome} | {100 * row.get('within_5pct', math.nan):.1f} % "
              f"| {100 * row.get('planner_within_5pct', math.nan):.1f} % | {row.get('smoothing', '-')} | {row.get('min_cm_s', math.nan):.2f} "
              f"| {row.get('max_tilt_deg', math.nan):.2f} ({row.get('max_tilt_spray_off_deg', math.nan):.2f}) | {row['exec_s']:.1f} | {row['timing_ms']:.0f} ({row['timing_cpu_ms']:.0f}) "
              f"| {row['plan_ms']:.0f} ({row['plan_cpu_ms']:.0f}) |", flush=True)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
