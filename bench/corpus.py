"""The test corpus (tests/corpus) end to end through the planner, against independent checks.

    .venv/bin/python bench/corpus.py [CASE ...] [--out bench/results/corpus.md] [--json FILE]
    .venv/bin/python bench/corpus.py --random 30 --seed 1 --jobs 2   # cases drawn at random (cases.random_cases)

Per case: the job is written (tests/corpus/cases.py), planned with fc.Planner (the outputs written
as `run` writes them, for report.json), then
- every cell of the uv grid is checked by the independent IK (tests/corpus/independent.py: own
  Panda kinematics, a batched solve and bounded least squares from 8 diverse seeds): the share of
  cells no configuration reaches within alpha;
- where the planner says infeasible, the ladder graph (tests/corpus/ladder.py) runs over the
  planner's pattern waypoints when Stage C ran, or else over a serpentine raster of the uv grid's
  cells built here (pass spacing as the job's, lines along v, then along u if that fails). A ladder
  that finds a continuous motion where the planner said no flags a false "infeasible";
- with --oracle, where the planner says infeasible, the seeded-continuation oracle
  (tests/corpus/oracle.py) runs over the grid's cells from the planner's start and diverse seeds: one
  that connects every cell flags a false "infeasible" too.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import freecover_cpp as fc  # noqa: E402
from freecover_cpp.outputs import write_outputs  # noqa: E402

from corpus import cases, independent, ladder, oracle  # noqa: E402


def ladder_waypoints(result, job):
    """(points, normals, source) the ladder runs over: the planner's waypoints if it made a pattern,
    else rasters over the grid built here (a list of candidates, lines along v first)."""
    if len(result.wp_points):
        return [(np.asarray(result.wp_points), np.asarray(result.wp_normals), "pattern")]
    step = max(1, int(round(job.task.pattern.spacing / min(job.task.cell))))
    out = []
    for along_v in (True, False):
        order = ladder.grid_raster(result.cell_jk, step, along_v)
        out.append((np.asarray(result.cell_points)[order], np.asarray(result.cell_normals)[order],
                    "raster_v" if along_v else "raster_u"))
    return out


def run_ladder(result, job):
    """The first ladder verdict that finds a motion, or the last one that did not."""
    alpha = np.radians(job.task.max_angle_deg)
    tool = job.robot.tool.matrix()
    verdict = None
    for points, normals, source in ladder_waypoints(result, job):
        t0 = time.perf_counter()
        lr = ladder.plan_ladder(points, normals, job.task.offset, alpha, tool)
        verdict = {"ok": lr.ok, "source": source, "waypoints": len(points), "break": lr.break_index,
                   "reason": lr.reason, "max_step": lr.max_joint_step, "time_s": time.perf_counter() - t0}
        if lr.ok:
            break
    return verdict


def run_oracle(result, job, config, case: cases.Case) -> dict:
    """The oracle's verdict over the plan's cells: cells connected of all, how many of them the planner left
    out of its start's component, the best tree's start, time."""
    vertices, faces = cases.world_mesh(case)
    verdict = oracle.check_plan(result, job, config, vertices, faces)
    held = np.array([str(s) in ("start", "connected") for s in result.cell_status], dtype=bool)
    covered = np.ones(verdict.cells, dtype=bool)
    covered[verdict.unreached] = False
    return {"connected": verdict.connected, "cells": verdict.cells, "left_out": int(np.sum(covered & ~held)),
            "start": verdict.start_label, "starts": verdict.starts, "time_s": verdict.time_s, "cpu_s": verdict.cpu_s}


def spot_on_speed(result, speed: float) -> dict:
    """The planner's share of the pass length with the spray spot within +-5 % of task.speed
    (r.metrics), and the same share on the worst pass: a pass is a run of steps between two painted
    samples (spraying, the tool axis on the part, as the planner counts them), each step (spot speed x
    period) counted toward its run; `passes_below` counts the runs under 95 %. The largest tilt of the
    tool axis from the normal over the painted samples and over those that meet the part with the spray
    off (r.metrics). NaN where nothing was timed."""
    spot = {"spot_within_5pct": float("nan"), "spot_worst_pass": float("nan"), "passes_below": 0,
            "smoothing_refused": result.path_smoothing_refused, "tilt_deg": float("nan"),
            "tilt_spray_off_deg": float("nan")}
    t, v, spray = np.asarray(result.traj_time), np.asarray(result.traj_spot_speed), np.asarray(result.traj_spray)
    if not result.feasible or len(t) < 2:
        return spot
    metrics = dict(result.metrics)
    spot.update(spot_within_5pct=float(metrics["spot_within_5pct_on_pass"]), tilt_deg=float(metrics["max_psi_samples_deg"]),
                tilt_spray_off_deg=float(metrics["max_psi_spray_off_deg"]))
    on = (spray[1:] == 1) & (spray[:-1] == 1) & np.isfinite(v[1:])
    step = np.where(on, v[1:] * np.diff(t), 0.0)
    within = on & (np.abs(v[1:] - speed) <= 0.05 * speed)
    starts = np.flatnonzero(on & ~np.concatenate([[False], on[:-1]]))
    ends = np.flatnonzero(on & ~np.concatenate([on[1:], [False]])) + 1
    shares = [step[a:b][within[a:b]].sum() / step[a:b].sum() for a, b in zip(starts, ends) if step[a:b].sum() > 0]
    if shares:
        spot.update(spot_worst_pass=float(min(shares)), passes_below=int(sum(s < 0.95 for s in shares)))
    return spot


def run_case(case: cases.Case, work: Path, with_ladder: bool = True, with_oracle: bool = False) -> dict:
    """Plans one case and runs the independent checks; returns the row's figures."""
    job_path = cases.write_case(case, work / case.name)
    job = fc.load_job(job_path)
    mesh = fc.load_mesh(job.mesh.file, units=job.mesh.units)
    config = job.to_config(mesh)
    t0 = time.perf_counter()
    try:
        result = fc.Planner(config).plan(mesh)
    except fc.InvalidInputError as exc:  # a job the planner refuses: recorded as such, no checks
        return {"case": case.name, "type": case.surface_type, "cells": 0, "area_cells": float("nan"),
                "feasible": False, "failed_stage": "input", "reason": f"rejected: {exc}",
                "plan_s": time.perf_counter() - t0, "timings_s": {}, "waypoints": 0, "infeasible_regions": None,
                "ik_unreachable": float("nan"), "ik_exact": float("nan"), "ik_s": 0.0, "ladder": None, "oracle": None,
                "spot_within_5pct": float("nan"), "spot_worst_pass": float("nan"), "passes_below": 0,
                "smoothing_refused": "", "tilt_deg": float("nan"), "tilt_spray_off_deg": float("nan"), "false_infeasible": False, "b_feasible_d_failed": False}
    plan_s = time.perf_counter() - t0
    out = write_outputs(job.output, job, mesh, config.robot, result, force=True, figures=False, config=config)
    report = json.loads((out / "report.json").read_text())
    tri = np.asarray(mesh.vertices)[np.asarray(mesh.faces)]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1).sum()
    row = {
        "case": case.name, "type": case.surface_type, "cells": len(result.cell_jk),
        "area_cells": float(area / (job.task.cell[0] * job.task.cell[1])), "feasible": bool(result.feasible),
        "failed_stage": result.failed_stage, "reason": result.reason, "plan_s": plan_s,
        "timings_s": dict(result.timings_s), "waypoints": len(result.wp_cell),
        "infeasible_regions": report.get("infeasible_regions"),
        **spot_on_speed(result, job.task.speed),
    }
    t0 = time.perf_counter()
    alpha = np.radians(job.task.max_angle_deg)
    reach = independent.reach_cells(result.cell_points, result.cell_normals, job.task.offset, alpha,
                                    job.robot.tool.matrix(), n_seeds=8)
    ok = np.array([r.reachable for r in reach], dtype=bool)
    tilt = np.array([r.tilt for r in reach])
    row.update(ik_unreachable=float(1 - ok.mean()) if len(ok) else float("nan"),
               ik_exact=float(np.mean(ok & (tilt < 1e-3))) if len(ok) else float("nan"),
               ik_s=time.perf_counter() - t0)
    row["ladder"] = run_ladder(result, job) if with_ladder and not result.feasible and len(result.cell_jk) else None
    row["oracle"] = (run_oracle(result, job, config, case)
                     if with_oracle and not result.feasible and len(result.cell_jk) else None)
    row["false_infeasible"] = bool(row["ladder"] and row["ladder"]["ok"]) or oracle_connects(row)
    row["b_feasible_d_failed"] = result.failed_stage in ("path", "timing")
    return row


def _run_case_args(args) -> dict:
    return run_case(*args)


def clip(text: str, limit: int) -> str:
    """`text` on one line, cut to `limit` characters at a word boundary with "..." marking the cut (a cut
    inside a word would leave "4.324 m" of "4.324 mm")."""
    text = " ".join(text.split())
    if len(text) <= limit:
        return text
    return text[: limit - 3].rsplit(" ", 1)[0].rstrip(",;:") + "..."


def outcome(row: dict) -> str:
    if row["feasible"]:
        return "planned"
    if row["failed_stage"] == "input":
        return clip(row["reason"], 110)
    return f"infeasible ({row['failed_stage']}): {clip(row['reason'], 90)}"


def ladder_text(row: dict) -> str:
    lr = row["ladder"]
    if lr is None:
        return "-"
    where = f"{lr['source']}, {lr['waypoints']} wp"
    if lr["ok"]:
        return f"motion ({where}, max step {lr['max_step']:.2f} rad)"
    return f"break at wp {lr['break']} ({lr['reason']}; {where})"


def oracle_connects(row: dict) -> bool:
    o = row["oracle"]
    return bool(o and o["connected"] == o["cells"])


def oracle_text(row: dict) -> str:
    o = row["oracle"]
    if o is None:
        return "-"
    flag = "FALSE INFEASIBLE: " if oracle_connects(row) else ""
    return (f"{flag}{o['connected']} of {o['cells']} cells connected, {o['left_out']} of them outside the "
            f"planner's start component ({o['time_s']:.0f} s, CPU {o['cpu_s']:.0f} s)")


def spot_text(row: dict) -> str:
    if not np.isfinite(row["spot_within_5pct"]):
        return "-"
    refused = "*" if row["smoothing_refused"] else ""
    return (f"{100 * row['spot_within_5pct']:.1f} % ({100 * row['spot_worst_pass']:.1f} %, "
            f"{row['passes_below']}){refused}")


def tilt_text(row: dict) -> str:
    if not np.isfinite(row.get("tilt_deg", float("nan"))):
        return "-"
    return f"{row['tilt_deg']:.1f} ({row['tilt_spray_off_deg']:.1f})"


def machine() -> str:
    cpu = platform.processor() or "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{platform.node()}, {cpu}, {os.cpu_count()} cores, Python {platform.python_version()}"


def write_markdown(rows, path: Path, started: str, load_before, load_after, ladder_run: bool,
                   oracle_run: bool = False) -> None:
    planned = sum(r["feasible"] for r in rows)
    false_inf = [r["case"] for r in rows if r["false_infeasible"]]
    b_not_d = [r["case"] for r in rows if r["b_feasible_d_failed"]]
    false_text = (f"{len(false_inf)} ({', '.join(false_inf) or 'none'})" if ladder_run or oracle_run
                  else "not checked (run with --no-ladder)")
    checks = " or ".join(c for c, run in (("the ladder", ladder_run), ("the oracle", oracle_run)) if run) or "the ladder"
    lines = [
        "# Corpus: the planner against independent checks",
        "",
        "`.venv/bin/python bench/corpus.py` (cases: tests/corpus/cases.py; checks: tests/corpus/independent.py,",
        "tests/corpus/ladder.py; they share no code with the planner's search or IK).",
        "",
        f"- machine: {machine()}",
        f"- started {started} UTC; load average (1, 5, 15 min) before {load_before}, after {load_after}",
        f"- {planned} of {len(rows)} cases planned end to end; false \"infeasible\" ({checks} finds a "
        f"motion): {false_text}; Stage B feasible but Stage D failed: "
        f"{len(b_not_d)} ({', '.join(b_not_d) or 'none'})",
        "- cells: in the planner's uv grid (area/cell: the mesh area over du * dv, for comparison).",
        "- IK unreach. = share of grid cells the independent IK (8 seeds) reaches with no configuration within",
        "  alpha; exact = share reached with the tool exactly on the normal. Time = Planner.plan wall time.",
        "- ladder: only where the planner says infeasible; over the planner's pattern when Stage C ran, else",
        "  over a serpentine raster of the grid built by the bench (raster_v: lines of constant u).",
        "- spot +-5 %: share of the pass length with the spray spot within +-5 % of task.speed (the planner's",
        "  figure over the steps between painted samples: spraying, the tool axis on the part), then the worst",
        "  pass's share and the number of passes (runs of such steps) under 95 %; * = the node smoothing",
        "  was refused and Stage B's own nodes were timed.",
        "- tilt: the largest angle of the tool axis from the normal over the painted samples (held to alpha),",
        "  and over the samples that meet the part with the spray off (no paint, not held).",
        "- oracle (--oracle): only where the planner says infeasible; the seeded continuation over the grid's",
        "  cells (tests/corpus/oracle.py): cells in its largest connected tree of all, how many of those the",
        "  planner's start component lacks, and its wall and CPU time. All connected proves a continuous",
        "  motion (FALSE INFEASIBLE); fewer proves nothing.",
        "",
        "| case | type | cells (area/cell) | planner outcome | time (s) | spot +-5 % (worst pass, passes < 95 %) "
        "| tilt deg (spray off) | IK unreach. | IK exact | ladder | false infeasible |" + (" oracle |" if oracle_run else ""),
        "|---|---|---|---|---|---|---|---|---|---|---|" + ("---|" if oracle_run else ""),
    ]
    for r in rows:
        flag = "**yes**" if r["false_infeasible"] else ("no" if r["ladder"] or r["oracle"] else "-")
        lines.append(f"| {r['case']} | {r['type']} | {r['cells']} ({r['area_cells']:.0f}) | {outcome(r)} | {r['plan_s']:.2f} | "
                     f"{spot_text(r)} | {tilt_text(r)} | {100 * r['ik_unreachable']:.0f} % | {100 * r['ik_exact']:.0f} % | {ladder_text(r)} | {flag} |"
                     + (f" {oracle_text(r)} |" if oracle_run else ""))
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="case names (default: all); see tests/corpus/cases.py")
    parser.add_argument("--out", type=Path, help="default bench/results/corpus.md (corpus_random.md with --random)")
    parser.add_argument("--json", type=Path, help="also write the rows as JSON")
    parser.add_argument("--no-ladder", action="store_true")
    parser.add_argument("--oracle", action="store_true",
                        help="run the seeded-continuation oracle (tests/corpus/oracle.py) where the planner says infeasible")
    parser.add_argument("--jobs", type=int, default=1, help="cases run side by side (processes)")
    parser.add_argument("--random", type=int, metavar="N", help="N cases drawn by cases.random_cases instead")
    parser.add_argument("--seed", type=int, default=1, help="the draw's seed for --random")
    args = parser.parse_args()
    if args.random and args.names:
        parser.error("give case names or --random, not both")
    if args.random:
        selected = cases.random_cases(args.random, args.seed)
    else:
        selected = [cases.CASES_BY_NAME[n] for n in args.names] if args.names else cases.CASES
    if args.out is None:
        args.out = ROOT / "bench" / "results" / ("corpus_random.md" if args.random else "corpus.md")
    started = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M")
    load_before = tuple(round(x, 1) for x in os.getloadavg())
    rows = []
    with tempfile.TemporaryDirectory(prefix="freecover-corpus-") as tmp:
        work = [(case, Path(tmp), not args.no_ladder, args.oracle) for case in selected]
        if args.jobs > 1:
            import multiprocessing

            # a spawned worker imports the corpus afresh: it draws the same random cases to know their placements
            init = (cases.random_cases, (args.random, args.seed)) if args.random else (None, ())
            pool = multiprocessing.get_context("spawn").Pool(args.jobs, initializer=init[0], initargs=init[1])
            results = pool.imap(_run_case_args, work)
        else:
            results = map(_run_case_args, work)
        for row in results:
            rows.append(row)
            lr = row["ladder"]
            print(f"{row['case']:42s} cells {row['cells']:4d} {clip(outcome(row), 60):60s} {row['plan_s']:6.2f}s "
                  f"spot {spot_text(row)} IK-unreach {100 * row['ik_unreachable']:3.0f}% ({row['ik_s']:.0f}s) ladder {ladder_text(row)}"
                  f"{' (%.0fs)' % lr['time_s'] if lr else ''}{' oracle ' + oracle_text(row) if row['oracle'] else ''}", flush=True)
            write_markdown(rows, args.out, started, load_before, "(still running)", not args.no_ladder, args.oracle)
    load_after = tuple(round(x, 1) for x in os.getloadavg())
    write_markdown(rows, args.out, started, load_before, load_after, not args.no_ladder, args.oracle)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1, default=str) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
