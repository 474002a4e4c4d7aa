"""A ladder-graph planner (Descartes-style) over a waypoint list, with the IK of independent.py.

Each waypoint i (surface point h_i, unit normal b_i toward the tool, in order) gets a rung of
joint configurations: the TCP at h_i + offset * b_i, its z axis on -b_i or tilted on rings at
alpha / 2 and alpha, turned about that axis every `roll_step`. The samples come from diverse seeds
(every sample, on every rung by default) and from the previous rung's connected configurations (a warm start toward the same
sample), so the arm's self-motion is followed as well as sampled; the roll changes along an edge
between neighbouring roll samples. Dynamic
programming then looks for one configuration per waypoint with every joint moving at most
`max_step` between consecutive waypoints. Nothing here uses freecover's search or IK.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np
from scipy.spatial.distance import cdist

from . import independent as ind


@dataclass
class LadderResult:
    ok: bool  # a continuous joint path through every waypoint exists (within max_step)
    break_index: int = -1  # the first waypoint no path reaches (-1 when ok)
    reason: str = ""  # "" | "no_ik" (no sample within alpha there) | "not_connected"
    joints: Optional[np.ndarray] = None  # (W, 7) when ok
    rung_sizes: List[int] = field(default_factory=list)
    max_joint_step: float = float("nan")  # rad, of the path found


def _perpendicular(axis: np.ndarray, reference: np.ndarray) -> np.ndarray:
    x = reference - (reference @ axis) * axis
    n = np.linalg.norm(x)
    if n < 1e-6:  # reference along the axis: any perpendicular
        x = np.eye(3)[int(np.argmin(np.abs(axis)))] - axis * axis[int(np.argmin(np.abs(axis)))]
        n = np.linalg.norm(x)
    return x / n


class Ladder:
    """Samples and searches; `roll_step` and `alpha` in rad, `offset` in m, `tool` 4x4 on the flange."""

    def __init__(self, offset: float = 0.10, alpha: float = np.radians(10), tool: Optional[np.ndarray] = None,
                 roll_step: float = np.radians(15), max_step: float = 0.35, ring: int = 6, seeds: int = 6,
                 fresh_seeds: int = 3, fresh_every: int = 1, per_sample: int = 2):
        self.offset, self.alpha, self.max_step = offset, alpha, max_step
        self.tool = ind.default_tool() if tool is None else tool
        self.rolls = np.arange(0, 2 * np.pi - 1e-9, roll_step)
        # (tilt, azimuth) of each axis sample: on the normal, then rings at alpha / 2 and 0.98 alpha
        tilts = [(0.0, 0.0)]
        tilts += [(alpha / 2, 2 * np.pi * k / ring) for k in range(ring)]
        tilts += [(0.98 * alpha, 2 * np.pi * (k + 0.5) / ring) for k in range(ring)]
        self.tilts = np.array(tilts)
        self.seeds, self.fresh_seeds, self.per_sample = seeds, fresh_seeds, per_sample
        self.fresh_every = fresh_every

    @property
    def samples_per_waypoint(self) -> int:
        return len(self.tilts) * len(self.rolls)

    def targets(self, h: np.ndarray, b: np.ndarray, reference: np.ndarray) -> np.ndarray:
        """(tilts * rolls, 4, 4) TCP poses for one waypoint; index = tilt_index * rolls + roll_index."""
        b = b / np.linalg.norm(b)
        a0 = -b
        e1 = _perpendicular(a0, reference)
        e2 = np.cross(a0, e1)
        poses = np.zeros((len(self.tilts), len(self.rolls), 4, 4))
        poses[..., 3, 3] = 1.0
        poses[..., :3, 3] = h + self.offset * b
        for i, (tilt, az) in enumerate(self.tilts):
            a = np.cos(tilt) * a0 + np.sin(tilt) * (np.cos(az) * e1 + np.sin(az) * e2)
            x0 = _perpendicular(a, reference)
            y0 = np.cross(a, x0)
            x = np.cos(self.rolls)[:, None] * x0 + np.sin(self.rolls)[:, None] * y0
            poses[i, :, :3, 0] = x
            poses[i, :, :3, 1] = np.cross(a, x)
            poses[i, :, :3, 2] = a
        return poses.reshape(-1, 4, 4)

    def _solve(self, poses, index, seeds, iterations):
        q, ok = ind.solve_poses(poses[index], seeds, self.tool, iterations=iterations)
        return q[ok], index[ok]

    def _rung(self, poses: np.ndarray, warm_q: np.ndarray, warm_index: np.ndarray, w: int):
        n_samples = len(poses)
        n_rolls = len(self.rolls)
        qs, idx = [], []  # configurations and their sample indices
        # fresh samples of every (tilt, roll) from diverse seeds: `seeds` of them on the first rung,
        # `fresh_seeds` on every `fresh_every`-th rung after, or when few configurations came through
        if w == 0 or w % self.fresh_every == 0 or len(warm_q) < n_rolls:
            count = self.seeds if w == 0 else self.fresh_seeds
            seeds = ind.diverse_seeds(poses[0, :3, 3], count)
            index = np.repeat(np.arange(n_samples), count)
            q, i = self._solve(poses, index, np.tile(seeds, (n_samples, 1)), 40)
            qs.append(q)
            idx.append(i)
        if len(warm_q):  # warm starts from the previous rung toward the same samples
            q, i = self._solve(poses, warm_index, warm_q, 25)
            qs.append(q)
            idx.append(i)
        q, i = np.concatenate(qs), np.concatenate(idx)
        if not len(q):
            return q, i
        # one configuration per 0.05 rad box and sample
        key = np.column_stack([i, np.round(q / 0.05).astype(np.int64)])
        _, keep = np.unique(key, axis=0, return_index=True)
        keep = np.sort(keep)
        return q[keep], i[keep]

    def plan(self, points: np.ndarray, normals: np.ndarray) -> LadderResult:
        """The ladder over waypoints (points, normals: (W, 3), base frame)."""
        points, normals = np.asarray(points, float), np.asarray(normals, float)
        mean_a = -normals.mean(axis=0)
        reference = np.eye(3)[int(np.argmin(np.abs(mean_a)))]  # the world axis least along the tool
        sizes: List[int] = []
        prev_q = np.zeros((0, 7))
        prev_index = np.zeros(0, dtype=int)
        cost = np.zeros(0)
        preds: List[np.ndarray] = []
        rungs: List[np.ndarray] = []
        for w, (h, b) in enumerate(zip(points, normals)):
            poses = self.targets(h, b, reference)
            q, index = self._rung(poses, prev_q, prev_index, w)
            sizes.append(len(q))
            if not len(q):
                return LadderResult(False, w, "no_ik", rung_sizes=sizes)
            if w == 0:
                new_cost = np.zeros(len(q))
                pred = np.full(len(q), -1)
            else:
                d = cdist(q, prev_q, metric="chebyshev")  # (new, prev)
                d[d > self.max_step] = np.inf
                total = d + cost[None, :]
                pred = np.argmin(total, axis=1)
                new_cost = total[np.arange(len(q)), pred]
                alive = np.isfinite(new_cost)
                if not alive.any():
                    return LadderResult(False, w, "not_connected", rung_sizes=sizes)
                q, index, pred, new_cost = q[alive], index[alive], pred[alive], new_cost[alive]
            # the cheapest `per_sample` configurations of each sample carry on
            order = np.lexsort((new_cost, index))
            first_of = np.r_[0, np.flatnonzero(np.diff(index[order])) + 1]
            rank = np.arange(len(order)) - np.repeat(first_of, np.diff(np.r_[first_of, len(order)]))
            keep = np.sort(order[rank < self.per_sample])
            q, index, pred, new_cost = q[keep], index[keep], pred[keep], new_cost[keep]
            rungs.append(q)
            preds.append(pred)
            prev_q, prev_index, cost = q, index, new_cost
        # back-track the cheapest path
        node = int(np.argmin(cost))
        path = []
        for w in range(len(rungs) - 1, -1, -1):
            path.append(rungs[w][node])
            node = int(preds[w][node])
        joints = np.array(path[::-1])
        step = float(np.abs(np.diff(joints, axis=0)).max()) if len(joints) > 1 else 0.0
        return LadderResult(True, -1, "", joints, sizes, step)


def plan_ladder(points: np.ndarray, normals: np.ndarray, offset: float = 0.10, alpha: float = np.radians(10),
                tool: Optional[np.ndarray] = None, **options) -> LadderResult:
    """Ladder(offset, alpha, tool, **options).plan(points, normals)."""
    return Ladder(offset, alpha, tool, **options).plan(points, normals)


def grid_raster(cell_jk: np.ndarray, step: int, along_v: bool = True) -> np.ndarray:
    """Cell indices of a serpentine raster over a uv grid, built here (not the planner's Stage C):
    scan lines every `step` rows of constant j (along_v) or constant k, each line walked from the end
    nearer the previous line's last cell, the lines joined through the rows between them (the cell
    of each row nearest the previous end), so consecutive waypoints stay a cell or so apart."""
    jk = np.asarray(cell_jk, dtype=int)
    line_of, pos_of = (jk[:, 0], jk[:, 1]) if along_v else (jk[:, 1], jk[:, 0])
    lines = np.unique(line_of)
    order: List[int] = []
    scan = lines[lines >= lines.min()][:: max(step, 1)]
    if scan[-1] != lines.max():
        scan = np.append(scan, lines.max())  # the last row is covered too
    last_pos = None
    previous_line = None
    for line in scan:
        if previous_line is not None:  # the connecting move through the rows in between
            for between in lines[(lines > previous_line) & (lines < line)]:
                cells = np.flatnonzero(line_of == between)
                order.append(int(cells[np.argmin(np.abs(pos_of[cells] - last_pos))]))
                last_pos = pos_of[order[-1]]
        cells = np.flatnonzero(line_of == line)
        cells = cells[np.argsort(pos_of[cells], kind="stable")]
        if last_pos is not None and abs(pos_of[cells[-1]] - last_pos) < abs(pos_of[cells[0]] - last_pos):
            cells = cells[::-1]
        order += [int(c) for c in cells]
        last_pos, previous_line = pos_of[cells[-1]], line
    return np.array(order, dtype=int)
