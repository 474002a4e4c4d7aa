"""Many jobs in one go: each planned (or, with place=True, placed) into its own output directory,
plus summary.csv. Jobs run side by side on local threads or as Ray tasks; a job already finished
(its line in the batch journal and its directory in place) is not run again.
"""

from __future__ import annotations

import csv
import io
import json
import os
import warnings
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence

from . import _core
from .job import Job, load_job
from .outputs import write_outputs

SUMMARY_COLUMNS = ("job", "outcome", "stage", "exec_time_min", "singularities_fixed", "candidates", "feasible_candidates",
                   "best_score", "out", "reason")
JOURNAL = ".batch-journal.jsonl"


def collect_jobs(inputs: Sequence[Path]) -> List[Path]:
    """Job files from the command line: each file as given; for a directory, its *.yaml files and
    its subfolders' job.yaml files, sorted. A missing input, or a directory without jobs, is bad input."""
    jobs: List[Path] = []
    for item in inputs:
        if item.is_dir():
            found = sorted(item.glob("*.yaml")) + sorted(item.glob("*/job.yaml"))
            if not found:
                raise _core.InvalidInputError(f"{item}: no job files (*.yaml, */job.yaml) in this directory")
            jobs += found
        elif item.is_file():
            jobs.append(item)
        else:
            raise _core.InvalidInputError(f"{item}: no such job file or directory")
    return jobs


def output_names(paths: Sequence[Path]) -> List[str]:
    """A distinct folder name per job: its file stem (its folder's name for a job.yaml), then with
    its parent folders prefixed until the names differ."""
    def name(p: Path, depth: int) -> str:
        parts = p.resolve().with_suffix("").parts
        parts = parts[:-1] if parts[-1] == "job" and depth == 0 and len(parts) > 1 else parts
        return "_".join(parts[-1 - depth:])

    depth = 0
    names = [name(p, 0) for p in paths]
    while len(set(names)) < len(names) and depth < 50:
        depth += 1
        names = [name(p, depth) for p in paths]
    if len(set(names)) < len(names):  # the same file given twice
        names = [f"{n}_{i}" for i, n in enumerate(names)]
    return names


def _load_checked(path: Path) -> Job:
    """The job, with its mesh and config checked: bad input raises naming the file."""
    from .mesh_io import MeshWarning, load_mesh

    job = load_job(path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MeshWarning)
        mesh = load_mesh(job.mesh.file, units=job.mesh.units)
    problems = job.to_config(mesh).validate()
    if problems:
        raise _core.InvalidInputError(f"{path}: " + "; ".join(problems))
    return job


def plan_job(job: Job, out: Path) -> Dict[str, Any]:
    """Plans one job into out (replacing it); its summary row."""
    from .mesh_io import MeshWarning, load_mesh

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MeshWarning)
        mesh = load_mesh(job.mesh.file, units=job.mesh.units)
    config = job.to_config(mesh)
    result = _core.Planner(config).plan(mesh)
    write_outputs(out, job, mesh, config.robot, result, force=True, config=config)
    row: Dict[str, Any] = {"outcome": "feasible" if result.feasible else "infeasible",
                           "stage": "" if result.feasible else result.failed_stage,
                           "reason": " ".join(result.reason.split())}
    if result.feasible:
        row.update(exec_time_min=result.metrics["exec_time_min"], singularities_fixed=result.singularities_fixed)
    return row


def _plan_task(_shared: None, item) -> Dict[str, Any]:
    job, out = item
    return plan_job(job, out)


def _place_row(rows: Sequence[Dict[str, Any]]) -> Dict[str, Any]:
    feasible = [r for r in rows if r["outcome"] == "feasible"]
    row: Dict[str, Any] = {"candidates": len(rows), "feasible_candidates": len(feasible)}
    if feasible:
        best = feasible[0]
        row.update(outcome="feasible", stage="", reason="", best_score=best["score"],
                   exec_time_min=best["exec_time_min"], singularities_fixed=best["singularities_fixed"])
    else:
        row.update(outcome="infeasible", stage="place", reason="no candidate placement plans end to end")
    return row


def _fmt(value: Any) -> str:
    if value is None:
        return ""
    return f"{value:.6g}" if isinstance(value, float) else str(value)


def run_batch(paths: Sequence[Path], out: Path, engine, place: bool = False, quiet: bool = True,
              max_jobs: Optional[int] = None) -> List[Dict[str, Any]]:
    """Runs every job (all are checked first) and writes out/NAME/ per job and out/summary.csv.
    Returns the summary rows in the order of `paths`."""
    from .placement import SearchProgress, StopSearch, place as place_job

    jobs = [_load_checked(p) for p in paths]
    names = output_names(paths)
    out.mkdir(parents=True, exist_ok=True)
    journal_path = out / JOURNAL
    done: Dict[str, Dict[str, Any]] = {}
    if journal_path.exists():
        for line in journal_path.read_text(encoding="utf-8").splitlines():
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                break
            if (out / row["out"]).is_dir():
                done[row["out"]] = row
    todo = [(job, name) for job, name in zip(jobs, names) if name not in done]
    if max_jobs is not None:
        todo, stopped = todo[:max_jobs], len(todo) > max_jobs
    else:
        stopped = False
    with open(journal_path, "a", encoding="utf-8") as journal:
        def finish(name: str, row: Dict[str, Any]) -> None:
            row = {"job": str(paths[names.index(name)]), "out": name, **row}
            done[name] = row
            journal.write(json.dumps(row, sort_keys=True) + "\n")
            journal.flush()

        if place:
            for job, name in todo:
                target = out / name
                rows = place_job(job, target, engine, force=True, quiet=quiet)
                finish(name, _place_row(rows))
        else:
            progress = SearchProgress(enabled=not quiet, desc="batch")
            progress.bar.total = len(todo)
            try:
                for i, row in engine.run(_plan_task, None, [(job, out / name) for job, name in todo]):
                    finish(todo[i][1], row)
                    progress.bar.update(1)
            finally:
                progress.close()
    if stopped:
        raise StopSearch(f"stopped after {len(done)} of {len(jobs)} jobs; rerun to go on")
    rows = [done[name] for name in names]
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(SUMMARY_COLUMNS)
    for r in rows:
        writer.writerow([_fmt(r.get(k)) for k in SUMMARY_COLUMNS])
    (out / "summary.csv").write_text(buffer.getvalue(), encoding="utf-8")
    return rows
