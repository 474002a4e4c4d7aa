"""Stage B's G hashed, to show that a change leaves G as it was (and its CPU time).

    .venv/bin/python bench/stage_b_hash.py [SPEC ...] [--repeats N] [--json FILE]
    .venv/bin/python bench/stage_b_hash.py --random 10 --seed 1   # corpus cases drawn at random

SPEC is a bundled arrangement (vase/arr3) or a corpus case name (tests/corpus/cases.py); default: all
12 arrangements and every corpus case. Each is planned up to Stage C (bench/feasibility_examples.py's
plan_until_pattern); the hash covers the edges, every cell's configuration (cell_q, exact bytes), the
reason and each infeasible region's reason. CPU seconds: time.process_time around each plan, the median
of the repeats. Run two builds on the same specs and compare the hashes.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import freecover_cpp as fc
from freecover_cpp import examples

ROOT = Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT.parent / "tests"))

from corpus import cases  # noqa: E402
from feasibility_examples import ARRANGEMENTS, plan_until_pattern  # noqa: E402


def load(spec, work: Path):
    """The job's config and mesh for a bundled arrangement (a name with '/') or a corpus case (a name or a Case)."""
    if isinstance(spec, str) and "/" in spec:
        path = examples.example_job(spec)
    else:
        case = cases.CASES_BY_NAME[spec] if isinstance(spec, str) else spec
        path = cases.write_case(case, work / case.name)
    job = fc.load_job(path)
    mesh = fc.load_mesh(job.mesh.file, units=job.mesh.units)
    return job.to_config(mesh), mesh


def g_hash(r: fc.PlanResult) -> str:
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(r.edges).tobytes())
    h.update(np.ascontiguousarray(r.cell_q).tobytes())
    h.update(r.reason.encode())
    for region in r.infeasible_regions or []:
        h.update(str(region.get("reason", "")).encode())
    return h.hexdigest()[:16]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("specs", nargs="*")
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--json", help="also write the rows to this file")
    parser.add_argument("--random", type=int, metavar="N", help="N corpus cases drawn by cases.random_cases instead")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    specs = (cases.random_cases(args.random, args.seed) if args.random
             else args.specs or ARRANGEMENTS + [c.name for c in cases.CASES])
    rows = []
    with tempfile.TemporaryDirectory() as work:
        for spec in specs:
            config, mesh = load(spec, Path(work))
            cpu = []
            for _ in range(args.repeats):
                t0 = time.process_time()
                r = plan_until_pattern(config, mesh)
                cpu.append(time.process_time() - t0)
            name = spec if isinstance(spec, str) else spec.name
            row = {"spec": name, "hash": g_hash(r), "components": r.num_components, "edges": int(r.edges.shape[0]),
                   "cpu_s": statistics.median(cpu), "reason": r.reason}
            rows.append(row)
            print(f"{name}\t{row['hash']}\t{row['components']}\t{row['edges']}\t{row['cpu_s']:.3f}\t{r.reason[:80]}",
                  flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
