"""Tables I and II of the paper for the four bundled surfaces in their three arrangements.

    .venv/bin/python bench/paper_tables.py [--out bench/results/paper_tables.md]

Plans every bundled job (examples NAME/arr1..arr3) with the installed freecover_cpp, and writes
Markdown tables with the paper's figures beside ours, plus the wall time of each whole run.
"""

import argparse
import math
import os
import platform
import subprocess
import time
import warnings
from datetime import date
from pathlib import Path

import freecover_cpp as fc
from freecover_cpp import examples

# The paper's Tables I and II: singularities fixed, then max psi, avg psi (deg), max speed, avg speed
# (cm/s), avg accel (cm/s^2), exec time (min), per surface and arrangement.
PAPER = {
    "curvy": [(0, 0, 0, 48.6, 7.1, 1.4, 1.42), (3, 4.9, 0.28, 45.3, 6.8, 1.3, 1.56), (16, 5.7, 0.43, 44.3, 6.6, 1.3, 1.74)],
    "cone": [(0, 0, 0, 47.6, 8.3, 1.5, 0.9), (4, 2.2, 0.15, 45.8, 7.9, 1.2, 1.13), (8, 6.1, 0.21, 45.2, 7.5, 0.9, 1.24)],
    "vase": [(0, 0, 0, 43.5, 13.6, 1.5, 0.41), (12, 4.7, 0.42, 41.7, 12.7, 1.4, 0.54), (35, 8.9, 0.72, 39.2, 12.5, 1.2, 0.61)],
    "corner": [(0, 0, 0, 33.8, 12.3, 2.0, 0.42), (4, 3.4, 0.41, 34.3, 11.6, 1.9, 0.48), (22, 5.5, 0.61, 31.2, 11.1, 1.7, 0.53)],
}


def plan(spec: str):
    job = fc.load_job(examples.example_job(spec))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fc.MeshWarning)
        mesh = fc.load_mesh(job.mesh.file, units=job.mesh.units)
    config = job.to_config(mesh)
    start = time.perf_counter()
    result = fc.Planner(config).plan(mesh)
    return result, time.perf_counter() - start


def machine() -> str:
    model = ""
    try:
        for line in subprocess.run(["lscpu"], capture_output=True, text=True).stdout.splitlines():
            if line.startswith("Model name"):
                model = line.split(":", 1)[1].strip()
    except OSError:
        pass
    return f"{os.cpu_count()} cores, {model or platform.processor()}, Python {platform.python_version()}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "paper_tables.md"))
    args = parser.parse_args()

    rows1, rows2 = [], []
    for name in PAPER:
        for k in (1, 2, 3):
            result, seconds = plan(f"{name}/arr{k}")
            p = PAPER[name][k - 1]
            stage = "feasible" if result.feasible else f"infeasible ({result.failed_stage})"
            rows1.append(f"| {name} | {k} | {p[0]} | {result.singularities_found} | {result.singularities_fixed} | "
                         f"{stage} | {len(result.cell_jk)} | {len(result.wp_cell)} | {seconds:.2f} |")
            m = result.metrics
            if result.feasible:
                ours = (f"{m['max_psi_deg']:.1f} | {m['avg_psi_deg']:.2f} | {m['max_speed_cm_s']:.1f} | "
                        f"{m['avg_speed_cm_s']:.1f} | {m['avg_accel_cm_s2']:.1f} | {m['exec_time_min']:.2f} | "
                        f"{m['peak_joint_velocity_fraction']:.2f} | {math.degrees(m['min_joint_limit_margin']):.1f}")
            else:
                ours = " | ".join(["-"] * 8)
            rows2.append(f"| {name} | {k} | {p[1]} / {p[2]} | {p[3]} / {p[4]} | {p[5]} | {p[6]} | {ours} |")
            print(rows1[-1])

    text = [
        "# The paper's Tables I and II, reproduced",
        "",
        f"Command: `.venv/bin/python bench/paper_tables.py`. Machine: {machine()}. Date: {date.today()}.",
        "Each row plans the bundled job `NAME/arrK` (`python -m freecover_cpp examples`) end to end.",
        "Our arrangements are our own (the paper does not give its poses), so the rows compare the same",
        "surfaces in similar placements, not the same placements.",
        "",
        "## Table I: singularities, and the whole run",
        "",
        "| surface | arr. | paper: fixed | found | fixed | outcome | cells | waypoints | run time (s) |",
        "|---|---|---|---|---|---|---|---|---|",
        *rows1,
        "",
        "## Table II: path and trajectory",
        "",
        "Paper columns: max / avg psi (deg), max / avg speed (cm/s), avg accel (cm/s^2), exec time (min).",
        "Ours add the peak joint velocity as a fraction of its limit and the smallest joint-limit margin (deg).",
        "",
        "| surface | arr. | paper psi | paper speed | paper accel | paper time | max psi | avg psi | max speed | "
        "avg speed | avg accel | exec time | peak dq/dq_max | min margin (deg) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
        *rows2,
        "",
    ]
    Path(args.out).write_text("\n".join(text))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
