"""Stage B (feasibility) on the bundled examples: the whole check in every arrangement.

    FREECOVER_CORE_DIR=build/<dir>/cpp/bindings PYTHONPATH=python .venv/bin/python bench/feasibility_examples.py

Each arrangement is planned `--repeats` times, stopping after Stage C (the pattern, which shows whether
the raster can follow G); the whole-check time is the median of r.timings_s['feasibility']. Per pair:
the wall time and J-cells of every pair check of the last run (PlanResult.pair_us / pair_jcells).
`--json FILE` also writes the rows, to compare two builds.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys

import numpy as np

import freecover_cpp as fc
from freecover_cpp import examples

ARRANGEMENTS = [f"{e.name}/arr{k}" for e in examples.EXAMPLES for k in examples.ARRANGEMENTS]


def plan_until_pattern(config: fc.PlannerConfig, mesh) -> fc.PlanResult:
    """Plans, cancelling once Stage C has started (the plan stops right after the pattern)."""
    started = {"pattern": False}

    def progress(stage: str, fraction: float) -> None:
        started["pattern"] = started["pattern"] or stage == "pattern"

    return fc.Planner(config).plan(mesh, progress=progress, cancel=lambda: started["pattern"])


def stage_b_feasible(r: fc.PlanResult) -> bool:
    return r.failed_stage != "feasibility" and r.num_components == 1 and all(
        s in ("start", "connected") for s in r.cell_status
    )


def measure(spec: str, repeats: int) -> dict:
    job = fc.load_job(examples.example_job(spec))
    mesh = fc.load_mesh(job.mesh.file, units=job.mesh.units)
    config = job.to_config(mesh)
    times, r = [], None
    for _ in range(repeats):
        r = plan_until_pattern(config, mesh)
        times.append(r.timings_s["feasibility"])
    stats = r.feasibility_stats
    pair_us = np.asarray(getattr(r, "pair_us", []), dtype=float)  # absent in builds before it: NaN columns
    return {
        "arrangement": spec,
        "cells": len(r.cell_status),
        "feasible": stage_b_feasible(r),
        "components": r.num_components,
        "connected": sum(s in ("start", "connected") for s in r.cell_status),
        "edges": int(r.edges.shape[0]),
        "pairs": stats["pairs_checked"],
        "jcells": stats["jcells_visited"],
        "exhausted": stats["pairs_exhausted"],
        "budget": stats["pairs_budget_reached"],
        "whole_s": statistics.median(times),
        "pair_median_us": float(np.median(pair_us)) if pair_us.size else float("nan"),
        "pair_p95_us": float(np.percentile(pair_us, 95)) if pair_us.size else float("nan"),
        "pattern_ok": bool(r.pattern_ok) if r.failed_stage != "feasibility" else None,
        "pattern_breaks": int(r.pattern_breaks) if r.failed_stage != "feasibility" else None,
        "pattern_detours": int(r.pattern_detours) if r.failed_stage != "feasibility" else None,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("arrangements", nargs="*", default=ARRANGEMENTS, help="e.g. vase/arr1 (default: all 12)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", help="also write the rows to this file")
    args = parser.parse_args()
    header = ("arrangement", "cells", "feasible", "components", "connected", "edges", "pairs", "jcells",
              "exhausted", "budget", "whole_s", "pair_median_us", "pair_p95_us", "pattern_ok", "pattern_breaks",
              "pattern_detours")
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    rows = []
    for spec in args.arrangements:
        row = measure(spec, args.repeats)
        rows.append(row)
        cells = [f"{row[h]:.3f}" if h == "whole_s" else f"{row[h]:.1f}" if h.endswith("_us") else str(row[h])
                 for h in header]
        print("| " + " | ".join(cells) + " |", flush=True)
    if args.json:
        with open(args.json, "w") as out:
            json.dump(rows, out, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
