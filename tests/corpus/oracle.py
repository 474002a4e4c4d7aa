"""A seeded-continuation oracle over a case's uv cells: is there one continuous joint motion that visits
every cell? Its own kinematics (independent.py); the collision check is a callable (fc.CollisionWorld's
body model: the bodies are not the search). Nothing here uses freecover's search or IK.

Graph. A node is (cell, q): q within the joint limits shrunk by LIMIT_MARGIN (0.03 rad), its TCP within
POSITION_TOL (0.1 mm) of the cell's point + offset * normal, its tool z axis within NODE_ALPHA_SHARE * alpha
(0.85 alpha) of -normal, collision-free. An edge joins two nodes of 4-neighbouring cells (or two nodes of one
cell) when, along the straight joint line between them,
- every joint moves at most MAX_STEP (0.35 rad, Stage B's max_joint_step);
- at SAMPLES - 1 (7) evenly spaced interior configurations the tool z stays within alpha of the normal
  interpolated between the two cells' normals, and none of them collides;
- the joint limits hold (a box is convex: the ends inside imply the line inside).
These are the planner's margins (0.03 rad, 0.85 alpha) and its step; the offset is held at the nodes, not
between them, and the line is collision-checked at the samples only (collision_checker: the job's
clearance, without the motion margins Stage B adds at its own configurations).

Search. Wavefront BFS from many starts at once (the planner's start cell and configuration, and the
independent diverse seeds solved at the centre and corner cells): each wave solves every frontier
(start, node -> unreached neighbour) pair in one batch by damped least squares from the node's q (a
continuation: the minimum-norm step stays near the seed), then keeps the pairs whose edges pass. Two
starts' trees whose nodes at one cell pass the edge rule are joined; a node within TWIN_TOL of a node of
a lower start in its joined tree is kept but not grown (it would grow the same). It stops when one joined
tree holds every cell, or no frontier is left.

A "yes" (every cell connected) is a proof that a continuous motion exists under the rules above: walking
the tree (each edge back and forth) visits every cell. OracleResult.nodes and .edges list it so that a
test can re-check them. A "no" proves nothing: the continuation follows one configuration per start and
cell, and holds each cell's centre, where the planner may reach a cell anywhere in it (a cell reachable
only off its centre, or only at a tilt over 0.85 alpha, stays unreached here).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, List, Optional, Sequence, Tuple

import numpy as np

from . import independent as ind

MAX_STEP = 0.35  # rad, per joint along an edge
LIMIT_MARGIN = 0.03  # rad, kept from each joint limit at the nodes
NODE_ALPHA_SHARE = 0.85  # a node's tilt <= this * alpha
POSITION_TOL = 1e-4  # m, a node's TCP from its cell's target
TWIN_TOL = 0.02  # rad: a node this near another of its joined tree is not grown further (same growth)
STEP_ITERATIONS = 20  # damped least-squares iterations of one continuation step (a neighbour 1-3 cm away)
SAMPLES = 8  # an edge is checked at t = k / SAMPLES, k = 1 .. SAMPLES - 1
LO, HI = ind.Q_MIN + LIMIT_MARGIN, ind.Q_MAX - LIMIT_MARGIN

Collides = Callable[[np.ndarray], bool]
Start = Tuple[int, np.ndarray, str]  # (cell, q, label)


@dataclass
class OracleResult:
    cells: int
    connected: int  # cells in the largest joined tree
    start_label: str  # the best tree's first start
    starts: int  # starts tried (after dropping duplicates)
    time_s: float  # wall
    cpu_s: float  # this process's CPU time (the machine may be shared)
    nodes: np.ndarray = field(repr=False)  # (n, 7) q of the best tree's nodes
    node_cell: np.ndarray = field(repr=False)  # (n,) their cells
    edges: np.ndarray = field(repr=False)  # (m, 2) node indices, the best tree's edges
    unreached: np.ndarray = field(repr=False)  # cells the best tree misses

    @property
    def all_connected(self) -> bool:
        return self.connected == self.cells


def _tilt_cos(t: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """cos of the angle between each tool z (B, 4, 4) and -normal (B, 3), the normals unit."""
    return -np.einsum("bi,bi->b", t[:, :3, 2], normals)


def solve(targets: np.ndarray, normals: np.ndarray, seeds: np.ndarray, tool: np.ndarray, alpha: float,
          iterations: int = 40, damping: float = 0.01) -> Tuple[np.ndarray, np.ndarray]:
    """Batched damped least squares from `seeds` (B, 7) toward TCP positions `targets` (B, 3) with the tool z
    within 0.9 * NODE_ALPHA_SHARE * alpha of -normals (B, 3, unit; a hinge residual: a tilt inside that cone
    costs nothing); joints clamped to [LO, HI], a joint at a bound that the step pushes out is held for the
    step. Returns (q, ok): ok = a node (position within POSITION_TOL, tilt within NODE_ALPHA_SHARE * alpha)."""
    cos_solve = np.cos(0.9 * NODE_ALPHA_SHARE * alpha)
    q = np.clip(np.array(seeds, dtype=float), LO, HI)
    active = np.arange(len(q))
    for _ in range(iterations):
        if not len(active):
            break
        axes, origins, t = ind.fk_frames(q[active], tool)
        p, z, n = t[:, :3, 3], t[:, :3, 2], normals[active]
        ep = targets[active] - p
        excess = cos_solve - _tilt_cos(t, n)
        done = (np.linalg.norm(ep, axis=1) < 0.1 * POSITION_TOL) & (excess <= 0)
        active, axes, origins, p, z, n, ep, excess = (x[~done] for x in (active, axes, origins, p, z, n, ep, excess))
        if not len(active):
            break
        jac = np.zeros((len(active), 4, 7))
        jac[:, :3] = ind.cross(axes, p[:, None] - origins).transpose(0, 2, 1)
        # row 4 is cos tilt, to be raised by the excess: d(cos tilt)/dq_i = -normal . (w_i x z)
        jac[:, 3] = np.where(excess[:, None] > 0, -np.einsum("bj,bij->bi", n, ind.cross(axes, z[:, None])), 0.0)
        scale = np.minimum(1.0, 0.05 / np.maximum(np.linalg.norm(ep, axis=1), 1e-12))  # at most 5 cm a step
        err = np.concatenate([ep * scale[:, None], np.maximum(excess, 0.0)[:, None]], axis=1)
        qa = q[active]
        for _pass in range(2):  # the second pass holds the joints the first pushed past a bound
            jjt = jac @ jac.transpose(0, 2, 1) + damping**2 * np.eye(4)
            dq = (jac.transpose(0, 2, 1) @ np.linalg.solve(jjt, err[:, :, None]))[:, :, 0]
            held = ((qa <= LO) & (dq < 0)) | ((qa >= HI) & (dq > 0))
            if not held.any():
                break
            jac = jac * ~held[:, None, :]
        q[active] = np.clip(qa + dq, LO, HI)
    return q, is_node(q, targets, normals, tool, alpha)


def is_node(q: np.ndarray, targets: np.ndarray, normals: np.ndarray, tool: np.ndarray, alpha: float) -> np.ndarray:
    """(B,) whether each q (B, 7) is a node for its target and unit normal (collisions aside)."""
    t = ind.fk(np.atleast_2d(q), tool)
    return ((np.linalg.norm(t[:, :3, 3] - targets, axis=1) < POSITION_TOL)
            & (_tilt_cos(t, normals) >= np.cos(NODE_ALPHA_SHARE * alpha)) & np.all((q >= LO) & (q <= HI), axis=1))


def edge_ok(qa: np.ndarray, qb: np.ndarray, na: np.ndarray, nb: np.ndarray, tool: np.ndarray, alpha: float) -> np.ndarray:
    """(B,) the edge rule's step and alpha tests for lines qa -> qb (B, 7) between cells with unit normals
    na, nb (B, 3); collisions are checked apart (edge_collides)."""
    if not len(qa):
        return np.zeros(0, bool)
    ok = np.max(np.abs(qb - qa), axis=1) <= MAX_STEP
    s = np.arange(1, SAMPLES) / SAMPLES
    qs = qa[:, None] + s[None, :, None] * (qb - qa)[:, None]  # (B, S-1, 7)
    ns = (1 - s)[None, :, None] * na[:, None] + s[None, :, None] * nb[:, None]
    ns /= np.linalg.norm(ns, axis=2, keepdims=True)
    cos_t = _tilt_cos(ind.fk(qs.reshape(-1, 7), tool), ns.reshape(-1, 3)).reshape(len(qa), -1)
    return ok & np.all(cos_t >= np.cos(alpha), axis=1)


def edge_collides(qa: np.ndarray, qb: np.ndarray, collides: Optional[Collides]) -> bool:
    """Whether qb or any interior sample of the line qa -> qb collides (qa is a node, checked already)."""
    if collides is None:
        return False
    return any(collides(qa + s * (qb - qa)) for s in np.arange(SAMPLES, 0, -1) / SAMPLES)


def neighbours(cell_jk: np.ndarray) -> np.ndarray:
    """(C, 4) the cell index of each cell's 4-neighbours in (j, k), -1 where there is none."""
    index = {(int(j), int(k)): i for i, (j, k) in enumerate(cell_jk)}
    return np.array([[index.get((int(j) + dj, int(k) + dk), -1) for dj, dk in ((1, 0), (-1, 0), (0, 1), (0, -1))]
                     for j, k in cell_jk], dtype=int).reshape(-1, 4)


def seeded_starts(cell_jk, targets, normals, tool, alpha, collides: Optional[Collides] = None,
                  n_seeds: int = 12) -> List[Start]:
    """Nodes from independent.diverse_seeds at the centre cell (nearest the targets' mean) and at the four
    corner cells of (j, k): the extremes of j + k and j - k."""
    jk = np.asarray(cell_jk)
    centre = int(np.argmin(np.linalg.norm(targets - targets.mean(0), axis=1)))
    picks = [centre] + [int(f(g)) for g in (jk[:, 0] + jk[:, 1], jk[:, 0] - jk[:, 1]) for f in (np.argmin, np.argmax)]
    picks = list(dict.fromkeys(picks))
    cell = np.repeat(picks, n_seeds)
    seeds = np.concatenate([ind.diverse_seeds(targets[i], n_seeds) for i in picks])
    q, ok = solve(targets[cell], normals[cell], seeds, tool, alpha, iterations=80)
    return [(int(cell[r]), q[r], f"diverse seed {r % n_seeds} at (j {jk[cell[r], 0]}, k {jk[cell[r], 1]})")
            for r in np.flatnonzero(ok) if collides is None or not collides(q[r])]


def _distinct(starts: Sequence[Start], tol: float = 0.05) -> List[Start]:
    out: List[Start] = []
    for s in starts:
        if not any(s[0] == o[0] and np.max(np.abs(s[1] - o[1])) < tol for o in out):
            out.append(s)
    return out


class _Joined:
    """Union-find over starts."""

    def __init__(self, n: int):
        self.parent = list(range(n))

    def find(self, a: int) -> int:
        while self.parent[a] != a:
            self.parent[a] = self.parent[self.parent[a]]
            a = self.parent[a]
        return a

    def union(self, a: int, b: int) -> None:
        self.parent[self.find(b)] = self.find(a)


def continuation(cell_jk, points, normals, offset: float, alpha: float, tool: np.ndarray,
                 starts: Sequence[Start] = (), collides: Optional[Collides] = None) -> OracleResult:
    """The oracle over the cells (points and normals toward the tool in the base frame, m; (j, k) indices),
    from `starts` (cell, q, label: the planner's start, say) plus seeded_starts. See the module's text."""
    t0, c0 = time.perf_counter(), time.process_time()
    points, normals = np.asarray(points, float), np.asarray(normals, float)
    normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    targets = points + offset * normals
    n_cells = len(points)
    nb = neighbours(np.asarray(cell_jk))
    given = [s for s in starts if is_node(s[1][None], targets[s[0]][None], normals[s[0]][None], tool, alpha)[0]
             and (collides is None or not collides(s[1]))]
    all_starts = _distinct(list(given) + seeded_starts(cell_jk, targets, normals, tool, alpha, collides))
    n_starts = len(all_starts)
    q = np.full((n_starts, n_cells, 7), np.nan)
    parent = np.full((n_starts, n_cells), -1)
    reached = np.zeros((n_starts, n_cells), bool)
    frontier = np.zeros((n_starts, n_cells), bool)
    for s, (cell, qs, _) in enumerate(all_starts):
        q[s, cell], reached[s, cell], frontier[s, cell] = qs, True, True
    joined, links = _Joined(n_starts), []  # links: (s, t, cell) where two trees were joined

    def best_group():
        groups: dict = {}
        for s in range(n_starts):
            groups.setdefault(joined.find(s), []).append(s)
        return max(groups.values(), key=lambda g: (reached[g].any(0).sum(), -g[0])) if groups else []

    while frontier.any() and n_starts:
        ss, aa = np.nonzero(frontier)
        ss, aa, bb = np.repeat(ss, 4), np.repeat(aa, 4), nb[aa].ravel()
        keep = (bb >= 0) & ~reached[ss, np.maximum(bb, 0)]
        ss, aa, bb = ss[keep], aa[keep], bb[keep]
        frontier[:] = False
        if not len(ss):
            break
        qb, ok = solve(targets[bb], normals[bb], q[ss, aa], tool, alpha, iterations=STEP_ITERATIONS)
        ok[ok] = edge_ok(q[ss[ok], aa[ok]], qb[ok], normals[aa[ok]], normals[bb[ok]], tool, alpha)
        for r in np.flatnonzero(ok):
            s, a, b = ss[r], aa[r], bb[r]
            if reached[s, b] or edge_collides(q[s, a], qb[r], collides):
                continue
            q[s, b], parent[s, b], reached[s, b], frontier[s, b] = qb[r], a, True, True
        _join(q, reached, frontier, joined, links, normals, tool, alpha, collides)
        if reached[best_group()].any(0).all():
            break
    group = best_group()
    return _result(all_starts, group, q, parent, reached, links, n_cells, time.perf_counter() - t0,
                   time.process_time() - c0)


def _join(q, reached, frontier, joined, links, normals, tool, alpha, collides) -> None:
    """Joins the trees of two starts in different groups when the node one of them just reached at a cell
    and the other's node there (the nearest of its group) pass the edge rule between each other."""
    ss, bb = np.nonzero(frontier)
    group = np.array([joined.find(t) for t in range(len(q))])
    d = np.max(np.abs(q[:, bb] - q[ss, bb][None]), axis=2)  # (starts, new nodes), NaN where not reached
    d[~reached[:, bb]] = np.inf
    same = group[:, None] == group[ss][None]
    # a node within TWIN_TOL of a lower start's node of its group grows as that one does: not expanded
    twin = np.any(same & (d < TWIN_TOL) & (np.arange(len(q))[:, None] < ss[None]), axis=0)
    frontier[ss[twin], bb[twin]] = False
    d[same] = np.inf
    cand = []
    for g in np.unique(group):
        members = np.flatnonzero(group == g)
        nearest = members[np.argmin(d[members], axis=0)]
        near = np.flatnonzero(d[nearest, np.arange(len(ss))] <= MAX_STEP)
        cand += [(int(nearest[i]), int(ss[i]), int(bb[i])) for i in near]
    if not cand:
        return
    t, s, b = np.array(cand).T
    ok = edge_ok(q[t, b], q[s, b], normals[b], normals[b], tool, alpha)
    for r in np.flatnonzero(ok):
        if joined.find(t[r]) != joined.find(s[r]) and not edge_collides(q[t[r], b[r]], q[s[r], b[r]], collides):
            joined.union(t[r], s[r])
            links.append((int(t[r]), int(s[r]), int(b[r])))


def _result(all_starts, group, q, parent, reached, links, n_cells, time_s, cpu_s) -> OracleResult:
    index: dict = {}
    nodes, node_cell, edges = [], [], []
    for s in group:
        for b in np.flatnonzero(reached[s]):
            index[(s, b)] = len(nodes)
            nodes.append(q[s, b])
            node_cell.append(b)
    for s in group:
        edges += [(index[(s, parent[s, b])], index[(s, b)]) for b in np.flatnonzero(reached[s]) if parent[s, b] >= 0]
    edges += [(index[(t, b)], index[(s, b)]) for t, s, b in links if (t, b) in index and (s, b) in index]
    covered = reached[group].any(0) if group else np.zeros(n_cells, bool)
    return OracleResult(cells=n_cells, connected=int(covered.sum()),
                        start_label=all_starts[group[0]][2] if group else "no start", starts=len(all_starts),
                        time_s=time_s, cpu_s=cpu_s, nodes=np.array(nodes).reshape(-1, 7), node_cell=np.array(node_cell, int),
                        edges=np.array(edges, int).reshape(-1, 2), unreached=np.flatnonzero(~covered))


def planner_starts(result) -> List[Start]:
    """The planner's start cell(s) and configuration, from a freecover PlanResult."""
    q = np.asarray(result.cell_q)
    return [(i, q[i], "planner start") for i, s in enumerate(result.cell_status) if str(s).endswith("start")]


def collision_checker(config, vertices: np.ndarray, faces: np.ndarray) -> Optional[Collides]:
    """q -> colliding, with fc.CollisionWorld for the job's config and the part (base frame); None when the
    job turns collisions off."""
    if not config.collision.enabled:
        return None
    import freecover_cpp as fc

    world = fc.CollisionWorld(config.robot, np.asarray(vertices, float), np.asarray(faces, np.int32), config.collision)
    return lambda q: bool(world.check(q, 0.0).colliding)


def check_plan(result, job, config, vertices, faces) -> OracleResult:
    """The oracle over a plan's cells (result.cell_points, cell_normals, cell_jk), from its start."""
    return continuation(result.cell_jk, result.cell_points, result.cell_normals, job.task.offset,
                        np.radians(job.task.max_angle_deg), job.robot.tool.matrix(), planner_starts(result),
                        collision_checker(config, vertices, faces))
