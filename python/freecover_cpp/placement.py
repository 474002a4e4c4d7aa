"""Where to put the part: a coarse-to-fine search of its pose in the robot base frame.

A candidate places the part, resting as the job gives it, with the centre of its bounding box at
(x, y), its lowest point at height z, turned by yaw_deg about the vertical through that centre
(0 = as the job gives it). Each candidate is one full `Planner.plan`, unless it is rejected without
one: a surface beyond the arm's reach (a sound bound from the joint frames), or a cell of a sample
that no IK reaches (reach_screen.py: the uv grid is built once in the part's frame and moved).
The coarse grid of the `placement:` steps is refined around the best candidates, halving the
steps each round, until a round finds nothing better than those it refined around. A round plans
only its most promising candidates in full: each first gets the plan up to its timing (Stages A-D,
which say no where the full plan would), and those that pass are ranked by an estimate of the
score's joint-limit margin term (the margin of the untimed path; it is the term that varies most
between placements) and the best COARSE_PLANS of the coarse grid, RANKED_PLANS of a refinement
round, are planned in full. Candidates,
their order and their figures do not depend on where they ran (threads, or a Ray cluster), so
placements.csv is the same bytes either way.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import io
import itertools
import json
import math
import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Dict, Iterable, List, Optional, Sequence, Tuple

import numpy as np
from scipy.spatial.transform import Rotation

from . import _core
from .job import Job, PlacementSpec, Pose, dump_job
from .outputs import check_target
from . import reach_screen
from .reach_screen import ReachScreen

COLUMNS = ("x", "y", "z", "yaw_deg", "outcome", "stage", "score", "level", "exec_time_min", "min_margin_deg",
           "peak_dq_fraction", "singularities_found", "singularities_fixed", "max_psi_deg", "coat_cv",
           "path_margin_deg", "estimate", "reason")
# The order rows are sorted in; "passed": planned up to its timing, not in full (ranked below those planned).
OUTCOMES = ("feasible", "passed", "infeasible", "unreachable")
REFINE_ROUNDS = 2  # at most, after the coarse grid, each halving the steps
REFINE_SEEDS = 3  # best candidates refined around, per round
COARSE_PLANS = 3 * REFINE_SEEDS  # coarse candidates planned in full: the best by their estimate
RANKED_PLANS = 4  # candidates planned in full per refinement round: the best by their estimate
# The score, higher is better: a weight per term; each term is printed with its value.
WEIGHTS = {"time": 1.0, "margin": 1.0, "velocity": 1.0, "singularities": 0.02, "coat": 1.0}
MARGIN_SATURATION_DEG = 20.0  # more joint-limit margin than this earns nothing more
JOURNAL = "journal.jsonl"


@dataclass(frozen=True)
class SearchSpace:
    """The resolved ranges (m, deg): each axis a (low, high) range, or heights a fixed list."""

    x: Tuple[float, float]
    y: Tuple[float, float]
    z: Optional[Tuple[float, float]]  # None when heights are given
    heights: Tuple[float, ...]
    yaw_deg: Tuple[float, float]
    step: Tuple[float, float, float, float]  # dx, dy, dz, dyaw: the coarse grid

    def coarse(self) -> List["Candidate"]:
        """The coarse grid, in a fixed order (yaw, z, x, y)."""
        zs = self.heights if self.z is None else _axis(*self.z, self.step[2])
        yaws = _axis(*self.yaw_deg, self.step[3], circular=True)
        xs, ys = _axis(*self.x, self.step[0]), _axis(*self.y, self.step[1])
        return [Candidate(x, y, z, yaw, 0) for yaw, z, x, y in itertools.product(yaws, zs, xs, ys)]

    def neighbours(self, c: "Candidate", level: int) -> List["Candidate"]:
        """The candidates one step of `level` (step / 2**level) from c along each axis (x, y, z when
        it is a range, yaw), inside the ranges: a pattern search, 2 per axis instead of 3**4 - 1."""
        h = [s / 2**level for s in self.step]
        moves = [(0.0, 0.0, 0.0, sign * h[3]) for sign in (-1, 1)]
        moves += [(0.0, 0.0, sign * h[2], 0.0) for sign in (-1, 1)] if self.z is not None else []
        moves += [(sign * h[0], 0.0, 0.0, 0.0) for sign in (-1, 1)] + [(0.0, sign * h[1], 0.0, 0.0) for sign in (-1, 1)]
        out = []
        for dx, dy, dz, dyaw in moves:
            n = Candidate(_r(c.x + dx), _r(c.y + dy), _r(c.z + dz), _wrap(c.yaw_deg + dyaw), level)
            if self.contains(n):
                out.append(n)
        return out

    def contains(self, c: "Candidate") -> bool:
        inside = lambda v, r: r[0] - 1e-9 <= v <= r[1] + 1e-9
        yaw_ok = self.yaw_deg[1] - self.yaw_deg[0] >= 360 - 1e-9 or inside(c.yaw_deg, self.yaw_deg)
        return inside(c.x, self.x) and inside(c.y, self.y) and (self.z is None or inside(c.z, self.z)) and yaw_ok

    def as_dict(self) -> Dict[str, Any]:
        return {k: (list(v) if v is not None else None) for k, v in dataclasses.asdict(self).items()}


@dataclass(frozen=True)
class Candidate:
    """One placement (m, deg) and the search round (level) that proposed it."""

    x: float
    y: float
    z: float
    yaw_deg: float
    level: int

    @property
    def key(self) -> Tuple[float, float, float, float]:
        return (self.yaw_deg, self.z, self.x, self.y)


def _r(v: float) -> float:
    """Coordinates on a 1e-6 grid, so that the same place reached twice is the same key."""
    return float(round(v, 6)) + 0.0  # + 0.0 turns -0.0 into 0.0


def _wrap(yaw: float) -> float:
    return _r((yaw + 180.0) % 360.0 - 180.0)


def _axis(lo: float, hi: float, step: float, circular: bool = False) -> List[float]:
    """lo, lo + step, ... up to hi; a full circle stops before lo + 360. A point range is [lo]."""
    if circular and hi - lo >= 360 - 1e-9:
        n = max(1, int(round(360.0 / step)))
        return [_wrap(lo + i * 360.0 / n) for i in range(n)]
    n = int(math.floor((hi - lo) / step + 1e-9))
    return [_r(lo + i * step) for i in range(n + 1)]


def reach_bound(robot, tool_xyz: Sequence[float]) -> Tuple[np.ndarray, float]:
    """(centre, radius): every TCP position of a revolute chain lies within radius of centre (the first
    joint's origin, which no joint moves): the sum of the rigid distances joint to joint, tip, tool."""
    frames = [np.asarray(f) for f in robot.joint_frames(np.zeros(robot.dof))]
    origins = [f[:3, 3] for f in frames]
    radius = sum(float(np.linalg.norm(b - a)) for a, b in zip(origins, origins[1:]))
    return origins[0], radius + float(np.linalg.norm(tool_xyz))


def default_space(job: Job, vertices: np.ndarray, robot) -> SearchSpace:
    """The job's `placement:` ranges, with the defaults for what it leaves out: the arm's comfortable
    workspace in x and y (in front of it, from 0.3 to 0.75 of its reach bound, and +-0.35 of it to
    the sides: x 0.35-0.8 m, y +-0.4 m for the Panda), the height as given, any yaw; coarse steps of
    0.15 m in x, 0.2 m in y, 0.1 m in z and 60 deg (4 x 5 x 6 = 120 candidates for the Panda)."""
    spec = job.placement or PlacementSpec()
    _, reach = reach_bound(robot, job.robot.tool.xyz)
    round5 = lambda v: round(v * 20.0) / 20.0
    lowest = float((vertices @ job.mesh.pose.matrix()[:3, :3].T + job.mesh.pose.matrix()[:3, 3])[:, 2].min())
    heights = spec.heights if spec.heights is not None else (() if spec.z is not None else (_r(lowest),))
    return SearchSpace(
        x=spec.x or (round5(0.3 * reach), round5(0.75 * reach)),
        y=spec.y or (-round5(0.35 * reach), round5(0.35 * reach)),
        z=spec.z,
        heights=tuple(heights),
        yaw_deg=spec.yaw_deg or (-180.0, 180.0),
        step=spec.step or (0.15, 0.2, 0.1, 60.0),
    )


@dataclass(frozen=True)
class MeshArrays:
    """What a plan needs of a mesh (metres, mesh frame), cheap to send to another process."""

    vertices: np.ndarray
    faces: np.ndarray
    warnings: Tuple[str, ...] = ()


@dataclass(frozen=True)
class SearchContext:
    """Everything a candidate's evaluation needs; picklable, so it can go to a Ray worker."""

    job: Job
    mesh: MeshArrays
    screen: Optional[ReachScreen] = None  # None: every candidate within the reach bound is planned
    # Stage B stops at the first sign of no (FeasibilityOptions.verdict_only): a yes and its figures are the
    # full search's (best_job.yaml plans in full); a no may be one a full search's rescue or regrowth saves.
    verdict_only: bool = True

    def pose(self, c: Candidate) -> Pose:
        """The mesh pose that puts the part at c (xyz to 1e-6 m, rpy to 1e-6 deg, as best_job.yaml has it)."""
        r0 = self.job.mesh.pose.matrix()[:3, :3]
        rot = Rotation.from_euler("z", c.yaw_deg, degrees=True).as_matrix() @ r0
        posed = self.mesh.vertices @ rot.T
        lo, hi = posed.min(axis=0), posed.max(axis=0)
        xyz = (c.x - 0.5 * (lo[0] + hi[0]), c.y - 0.5 * (lo[1] + hi[1]), c.z - lo[2])
        yaw, pitch, roll = Rotation.from_matrix(rot).as_euler("ZYX", degrees=True)
        return Pose(xyz=tuple(_r(v) for v in xyz), rpy_deg=tuple(_r(v) for v in (roll, pitch, yaw)))

    def job_at(self, c: Candidate) -> Job:
        return dataclasses.replace(self.job, mesh=dataclasses.replace(self.job.mesh, pose=self.pose(c)), placement=None)


def evaluate(ctx: SearchContext, c: Candidate) -> Dict[str, Any]:
    """The CSV row of one candidate: the checks without a plan, then a full plan, its figures and its score."""
    row, config = _unplanned(ctx, c)
    if row.get("outcome") == "unreachable":
        return row
    result = _core.Planner(config).plan(ctx.mesh)
    if not result.feasible:
        row.update(outcome="infeasible", stage=result.failed_stage, reason=" ".join(result.reason.split()))
        return row
    m = result.metrics
    row.update(
        outcome="feasible", stage="", reason="",
        exec_time_min=m["exec_time_min"],
        min_margin_deg=math.degrees(m["min_joint_limit_margin"]),
        peak_dq_fraction=m["peak_joint_velocity_fraction"],
        singularities_found=result.singularities_found,
        singularities_fixed=result.singularities_fixed,
        max_psi_deg=m["max_psi_deg"],
        coat_cv=dict(result.coat).get("cv"),
    )
    row["score"] = sum(WEIGHTS[k] * v for k, v in score_terms(row).items())
    return row


def triage(ctx: SearchContext, c: Candidate) -> Dict[str, Any]:
    """The row of a candidate planned up to its timing (the plan stopped once Stage D has its path): a no
    is the row the full plan would give; a yes is outcome "passed" with its untimed path's smallest
    joint-limit margin and the estimate from it."""
    row, config = _unplanned(ctx, c)
    if row.get("outcome") == "unreachable":
        return row
    stages: List[str] = []
    result = _core.Planner(config).plan(ctx.mesh, progress=lambda stage, fraction: stages.append(stage),
                                        cancel=lambda: "path" in stages)
    if result.reason != "cancelled":
        row.update(outcome="infeasible", stage=result.failed_stage, reason=" ".join(result.reason.split()))
        return row
    q = np.asarray(result.joints, dtype=float)
    lower, upper = np.asarray(config.robot.limits.lower), np.asarray(config.robot.limits.upper)
    margin = math.degrees(float(np.minimum(q - lower, upper - q).min()))
    row.update(outcome="passed", stage="rank", path_margin_deg=margin,
               reason="planned up to its timing; not in full: others of its round have a larger estimate",
               estimate=WEIGHTS["margin"] * min(margin, MARGIN_SATURATION_DEG) / MARGIN_SATURATION_DEG)
    return row


def _unplanned(ctx: SearchContext, c: Candidate):
    """(row, config) of candidate c: the row "unreachable" when the checks without a plan reject it."""
    row: Dict[str, Any] = {"x": c.x, "y": c.y, "z": c.z, "yaw_deg": c.yaw_deg, "level": c.level}
    job = ctx.job_at(c)
    config = job.to_config()
    config.feasibility.verdict_only = ctx.verdict_only
    rejected = rejection(ctx, job, config)
    if rejected is not None:
        row.update(outcome="unreachable", stage=rejected[0], reason=rejected[1])
    return row, config


def rejection(ctx: SearchContext, job: Job, config) -> Optional[Tuple[str, str]]:
    """(stage, reason) when the candidate (job, config: the job at it) cannot plan, found without a plan:
    a surface point beyond the arm's reach bound ("reach"), then the IK screen ("screen"); else None."""
    centre, radius = reach_bound(config.robot, job.robot.tool.xyz)
    pose = job.mesh.pose.matrix()
    farthest = float(np.linalg.norm(ctx.mesh.vertices @ pose[:3, :3].T + pose[:3, 3] - centre, axis=1).max())
    if farthest - job.task.offset > radius:
        return "reach", f"a surface point is {farthest:.3f} m from the first joint; the tool reaches {radius:.3f} m"
    unreached = ctx.screen.check(config, ctx.mesh.vertices, ctx.mesh.faces) if ctx.screen is not None else None
    return ("screen", unreached) if unreached is not None else None


def score_terms(row: Dict[str, Any]) -> Dict[str, float]:
    """The unweighted terms of a feasible row's score (higher is better)."""
    terms = {
        "time": -row["exec_time_min"],
        "margin": min(row["min_margin_deg"], MARGIN_SATURATION_DEG) / MARGIN_SATURATION_DEG,
        "velocity": 1.0 - row["peak_dq_fraction"],
        "singularities": -float(row["singularities_fixed"]),
    }
    if row.get("coat_cv") is not None:
        terms["coat"] = -row["coat_cv"]
    return terms


def describe_score(row: Dict[str, Any]) -> str:
    """The score of a feasible row, term by term."""
    names = {"time": "-exec_time_min", "margin": f"min(margin_deg, {MARGIN_SATURATION_DEG:g})/{MARGIN_SATURATION_DEG:g}",
             "velocity": "(1 - peak dq/dq_max)", "singularities": "-singularities_fixed", "coat": "-coat_cv"}
    parts = [f"{WEIGHTS[k]:g} * {names[k]} ({v:+.3f})" for k, v in score_terms(row).items()]
    return f"score {row['score']:.4f} = " + " + ".join(parts)


# --- running many candidates -------------------------------------------------------------------


class StopSearch(Exception):
    """The search stopped early (max_candidates reached); the journal keeps what it finished."""


def search(ctx: SearchContext, space: SearchSpace, engine, journal: Optional["Journal"] = None, progress=None,
           max_candidates: Optional[int] = None) -> List[Dict[str, Any]]:
    """The rows of every candidate evaluated, sorted best first. Candidates already in the journal are
    not planned again; each new row is appended to it as it is found (a "passed" row, then its full
    plan's row if it ranks among its round's best)."""
    journal = journal if journal is not None else Journal(None, "")
    rows: Dict[Tuple, Dict[str, Any]] = {}
    new = 0

    def record(row: Dict[str, Any]) -> None:
        first = _candidate(row).key not in rows
        rows[_candidate(row).key] = row
        journal.append(row)
        if progress is not None and first:
            progress.done(row, rows.values())

    level_candidates = space.coarse()
    refined_around: List[Tuple] = []
    for level in range(REFINE_ROUNDS + 1):
        todo = [c for c in _unique(level_candidates) if c.key not in rows]
        for c in todo:
            if c.key in journal.rows:
                rows[c.key] = journal.rows[c.key]
        fresh = [c for c in todo if c.key not in rows]
        if progress is not None:
            progress.add(len(todo), sum(1 for c in todo if c.key in rows), rows.values())
        stop = max_candidates is not None and new + len(fresh) > max_candidates
        fresh = fresh[: max(0, max_candidates - new)] if stop else fresh
        for i, row in engine.run(triage, ctx, fresh):
            new += 1
            record(row)
        if stop:
            raise StopSearch(f"stopped after {new} new candidates ({len(rows)} in the journal); rerun to go on")
        chosen = ranked([rows[c.key] for c in todo], COARSE_PLANS if level == 0 else RANKED_PLANS)
        for i, row in engine.run(evaluate, ctx, [_candidate(r) for r in chosen]):
            record(dict(row, path_margin_deg=chosen[i]["path_margin_deg"], estimate=chosen[i]["estimate"]))
        seeds = [r for r in sort_rows(rows.values()) if r["outcome"] == "feasible"][:REFINE_SEEDS]
        if level > 0 and [_candidate(r).key for r in seeds] == refined_around:
            break  # the round found nothing better than the candidates it refined around: a finer one would not
        refined_around = [_candidate(r).key for r in seeds]
        level_candidates = [n for r in seeds for n in space.neighbours(_candidate(r), level + 1)]
    return sort_rows(rows.values())


def ranked(round_rows: Sequence[Dict[str, Any]], plans: int) -> List[Dict[str, Any]]:
    """The rows of a round still to plan in full: of its rows that passed (those planned in full since
    included), the best `plans` by estimate (ties: the larger margin, then by pose), less those planned."""
    passed = [r for r in round_rows if r.get("estimate") is not None]
    key = lambda r: (-r["estimate"], -r["path_margin_deg"], r["yaw_deg"], r["z"], r["x"], r["y"])
    return [r for r in sorted(passed, key=key)[:plans] if r["outcome"] == "passed"]


def _unique(candidates: Iterable[Candidate]) -> List[Candidate]:
    seen, out = set(), []
    for c in candidates:
        if c.key not in seen:
            seen.add(c.key)
            out.append(c)
    return out


def _candidate(row: Dict[str, Any]) -> Candidate:
    return Candidate(row["x"], row["y"], row["z"], row["yaw_deg"], row["level"])


def sort_rows(rows: Iterable[Dict[str, Any]]) -> List[Dict[str, Any]]:
    """Feasible first, best score first (compared as written, %.6g), then by level and pose."""
    def key(r):
        score = float(_fmt(r.get("score"))) if r.get("score") is not None else 0.0
        return (OUTCOMES.index(r["outcome"]), -score, r["level"], r["yaw_deg"], r["z"], r["x"], r["y"])
    return sorted(rows, key=key)


class ThreadEngine:
    """Calls on local threads (Planner.plan releases the GIL), results as they finish."""

    def __init__(self, workers: Optional[int] = None):
        self.workers = workers or len(os.sched_getaffinity(0))

    def run(self, fn: Callable, shared: Any, items: Sequence[Any]):
        """(index, fn(shared, items[index])) for every item, in the order they finish."""
        from concurrent.futures import ThreadPoolExecutor, as_completed

        with ThreadPoolExecutor(max_workers=self.workers, thread_name_prefix="freecover") as pool:
            futures = {pool.submit(fn, shared, item): i for i, item in enumerate(items)}
            try:
                for f in as_completed(futures):
                    yield futures[f], f.result()
            finally:
                for f in futures:
                    f.cancel()


class RayEngine:
    """Calls as Ray tasks (a few items each): on the running Ray instance if there is one, else on
    `address` ("auto": the cluster this machine belongs to)."""

    def __init__(self, address: str, chunk: int = 4):
        try:
            import ray
        except ImportError:
            raise _core.InvalidInputError("--ray needs Ray: pip install 'freecover_cpp[ray]'") from None
        self.ray = ray
        self.chunk = chunk
        if not ray.is_initialized():
            try:
                ray.init(address=address, include_dashboard=False, log_to_driver=False)
            except ConnectionError as exc:
                raise _core.InvalidInputError(f"--ray {address}: no Ray cluster there ({exc})") from None
        self._task = ray.remote(_call_many)

    def run(self, fn: Callable, shared: Any, items: Sequence[Any]):
        shared_ref = self.ray.put(shared)
        starts = range(0, len(items), self.chunk)
        pending = {self._task.remote(fn, shared_ref, list(items[i:i + self.chunk])): i for i in starts}
        while pending:
            ready, _ = self.ray.wait(list(pending), num_returns=1)
            for ref in ready:
                first = pending.pop(ref)
                yield from enumerate(self.ray.get(ref), start=first)


def _call_many(fn: Callable, shared: Any, items: Sequence[Any]) -> List[Any]:
    return [fn(shared, item) for item in items]


def make_engine(ray_address: Optional[str] = None, workers: Optional[int] = None):
    """Ray tasks on `ray_address` when given, else threads on `workers` (default: every local core)."""
    return RayEngine(ray_address) if ray_address else ThreadEngine(workers)


# --- the journal, the outputs ------------------------------------------------------------------


class Journal:
    """Finished candidates, one JSON line each after a header naming what was searched; a journal
    written for another job or other ranges is started anew."""

    def __init__(self, path: Optional[Path], fingerprint: str):
        """path None: a journal kept in memory only."""
        self.path = path
        self.rows: Dict[Tuple, Dict[str, Any]] = {}
        self._file = None
        if path is None:
            return
        lines = path.read_text(encoding="utf-8").splitlines() if path.exists() else []
        if lines and _header(lines[0]) == fingerprint:
            for line in lines[1:]:
                try:
                    row = json.loads(line)
                except json.JSONDecodeError:  # the last line of an interrupted write
                    break
                self.rows[_candidate(row).key] = row
        else:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps({"journal": "freecover placements", "fingerprint": fingerprint}) + "\n",
                            encoding="utf-8")
        self._file = open(path, "a", encoding="utf-8")

    def append(self, row: Dict[str, Any]) -> None:
        if self._file is not None:
            self._file.write(json.dumps(row, sort_keys=True) + "\n")
            self._file.flush()

    def close(self) -> None:
        if self._file is not None:
            self._file.close()


def _header(line: str) -> Optional[str]:
    try:
        return json.loads(line).get("fingerprint")
    except (json.JSONDecodeError, AttributeError):
        return None


def fingerprint(ctx: SearchContext, space: SearchSpace) -> str:
    data = {"job": ctx.job.resolved(base_dir="/"), "space": space.as_dict(), "columns": COLUMNS,
            "refine": [REFINE_ROUNDS, REFINE_SEEDS, COARSE_PLANS, RANKED_PLANS], "weights": WEIGHTS, "version": _core.__version__,
            "verdict_only": ctx.verdict_only,
            "screen": reach_screen.SETTINGS if ctx.screen is not None else None,
            "mesh": hashlib.sha256(ctx.mesh.vertices.tobytes() + ctx.mesh.faces.tobytes()).hexdigest()}
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _fmt(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def placements_csv(rows: Sequence[Dict[str, Any]]) -> str:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(COLUMNS)
    for r in rows:
        writer.writerow([_fmt(r.get(k)) for k in COLUMNS])
    return out.getvalue()


def staging_dir(target: Path) -> Path:
    """Where a search in progress keeps its journal: a fixed hidden sibling of the output directory,
    so that a rerun finds it."""
    return target.with_name(f".{target.name}.place-partial")


def write_placement_outputs(target: Path, ctx: SearchContext, rows: Sequence[Dict[str, Any]], force: bool) -> None:
    """placements.csv, placement.png and best_job.yaml (when a candidate is feasible) into target,
    by renaming the staging directory (which holds the journal) into place."""
    staging = staging_dir(target)
    (staging / "placements.csv").write_text(placements_csv(rows), encoding="utf-8")
    draw_placements(rows, staging / "placement.png", reach_bound(ctx.job.robot_model(), ctx.job.robot.tool.xyz)[1])
    if rows and rows[0]["outcome"] == "feasible":
        write_best_job(staging / "best_job.yaml", target, ctx, rows[0])
    if target.exists():
        check_target(target, force)
        shutil.rmtree(target)
    os.rename(staging, target)


def write_best_job(path: Path, target: Path, ctx: SearchContext, row: Dict[str, Any]) -> None:
    """The job at the best placement; paths relative to target, its output in target/best."""
    job = ctx.job_at(_candidate(row)).with_output(target / "best")
    data = job.resolved(base_dir=target)
    dump_job(data, path)


def draw_placements(rows: Sequence[Dict[str, Any]], path: Path, reach: float) -> None:
    """The feasible region over x-y, one panel per yaw, coloured by score (the best over z), with the
    robot base at the origin and the arm's reach bound."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    yaws = sorted({r["yaw_deg"] for r in rows}) or [0.0]
    cols = min(4, len(yaws))
    nrows = math.ceil(len(yaws) / cols)
    fig = Figure(figsize=(3.2 * cols + 1.0, 3.2 * nrows), dpi=100, layout="constrained")
    canvas = FigureCanvasAgg(fig)
    feasible = [r for r in rows if r["outcome"] == "feasible"]
    scores = [r["score"] for r in feasible] or [0.0]
    vmin, vmax = min(scores), max(scores) if max(scores) > min(scores) else min(scores) + 1e-9
    xs = [r["x"] for r in rows] + [0.0]
    ys = [r["y"] for r in rows] + [0.0]
    best = feasible[0] if feasible else None
    mappable = None
    for i, yaw in enumerate(yaws):
        ax = fig.add_subplot(nrows, cols, i + 1)
        here = [r for r in rows if r["yaw_deg"] == yaw]
        bad = [r for r in here if r["outcome"] != "feasible"]
        ax.scatter([r["x"] for r in bad], [r["y"] for r in bad], marker="x", s=14, c="0.6", linewidths=0.8)
        top: Dict[Tuple[float, float], Dict[str, Any]] = {}
        for r in here:
            if r["outcome"] == "feasible" and ((r["x"], r["y"]) not in top or r["score"] > top[(r["x"], r["y"])]["score"]):
                top[(r["x"], r["y"])] = r
        if top:
            mappable = ax.scatter([r["x"] for r in top.values()], [r["y"] for r in top.values()],
                                  c=[r["score"] for r in top.values()], cmap="viridis", vmin=vmin, vmax=vmax, s=30)
        if best is not None and best["yaw_deg"] == yaw:
            ax.scatter([best["x"]], [best["y"]], marker="*", s=180, facecolors="none", edgecolors="red", linewidths=1.5)
        ax.add_patch(Circle((0, 0), 0.08, color="0.25"))
        ax.add_patch(Circle((0, 0), reach, fill=False, ls="--", color="0.5", lw=0.8))
        ax.annotate("", xy=(0.15, 0), xytext=(0, 0), arrowprops={"arrowstyle": "->", "color": "0.25"})
        ax.set_xlim(min(xs) - 0.12, max(xs) + 0.12)
        ax.set_ylim(min(ys) - 0.12, max(ys) + 0.12)
        ax.set_aspect("equal")
        ax.set_title(f"yaw {yaw:g} deg", fontsize=9)
        ax.set_xlabel("x (m)", fontsize=8)
        ax.set_ylabel("y (m)", fontsize=8)
        ax.tick_params(labelsize=7)
    if mappable is not None:
        fig.colorbar(mappable, ax=fig.axes, label="score (higher is better)", shrink=0.8)
    fig.suptitle(f"placements: {len(feasible)} of {len(rows)} plan end to end (red star: best; base at the origin)",
                 fontsize=10)
    canvas.print_png(str(path))


# --- the whole command --------------------------------------------------------------------------


class SearchProgress:
    """A tqdm bar: candidates done, feasible so far, the best score."""

    def __init__(self, enabled: bool, desc: str = "place"):
        from tqdm import tqdm

        self.bar = tqdm(total=0, desc=desc, unit="cand", disable=not enabled, dynamic_ncols=True, leave=True)

    def add(self, total: int, already: int, rows) -> None:
        self.bar.total += total
        self.bar.update(already)
        self._postfix(rows)

    def done(self, row, rows) -> None:
        self.bar.update(1)
        self._postfix(rows)

    def _postfix(self, rows) -> None:
        feasible = [r["score"] for r in rows if r["outcome"] == "feasible"]
        best = f"{max(feasible):.3f}" if feasible else "-"
        self.bar.set_postfix_str(f"feasible {len(feasible)}, best {best}", refresh=False)

    def close(self) -> None:
        self.bar.close()


def load_context(job: Job) -> SearchContext:
    import warnings

    from .mesh_io import MeshWarning, load_mesh

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MeshWarning)
        mesh = load_mesh(job.mesh.file, units=job.mesh.units)
    config = job.to_config(mesh)  # bad input shows here, before any search
    arrays = MeshArrays(np.ascontiguousarray(mesh.vertices, dtype=float), np.ascontiguousarray(mesh.faces, dtype=np.int32),
                        tuple(mesh.warnings))
    return SearchContext(job=job, mesh=arrays, screen=ReachScreen.build(arrays, config))


def place(job: Job, target: Path, engine, force: bool = False, quiet: bool = True,
          max_candidates: Optional[int] = None, echo: Callable[[str], None] = print) -> List[Dict[str, Any]]:
    """Searches placements for `job` and writes target/{placements.csv, placement.png, best_job.yaml,
    journal.jsonl}. Resumes from target's staging journal. Returns the rows, best first."""
    target = check_target(target, force)
    ctx = load_context(job)
    space = default_space(job, ctx.mesh.vertices, ctx.job.robot_model())
    journal = Journal(staging_dir(target) / JOURNAL, fingerprint(ctx, space))
    if journal.rows and not quiet:
        echo(f"resuming: {len(journal.rows)} candidates already in {journal.path}")
    progress = SearchProgress(enabled=not quiet)
    try:
        rows = search(ctx, space, engine, journal, progress, max_candidates)
    finally:
        progress.close()
        journal.close()
    write_placement_outputs(target, ctx, rows, force)
    return rows
