"""The Panda's kinematics in numpy, written from the modified-DH table of panda.md, and a per-cell
reachability check that shares no code with freecover's robot model or search.

Frames: base = panda_link0, flange = panda_link8; the TCP is `tool` (4x4) on top of the flange, its
z axis the approach vector. Units: metres, radians.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np
from scipy.optimize import least_squares

# Modified DH (Craig): frame i from frame i-1 = RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(q_i) TransZ(d_i).
DH_A = np.array([0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088])
DH_D = np.array([0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0])
DH_ALPHA = np.array([0.0, -np.pi / 2, np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, np.pi / 2])
FLANGE_D = 0.107
Q_MIN = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
Q_MAX = np.array([2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
READY = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])


def default_tool(length: float = 0.10) -> np.ndarray:
    """The job's default TCP: `length` m along the flange z axis."""
    t = np.eye(4)
    t[2, 3] = length
    return t


def _fixed(alpha: float, a: float) -> np.ndarray:
    c, s = np.cos(alpha), np.sin(alpha)
    return np.array([[1, 0, 0, a], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


_FIXED = np.stack([_fixed(al, a) for al, a in zip(DH_ALPHA, DH_A)])


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the last axis (3), broadcasting; faster than np.cross on small batches."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], -1)


# Frame i = frame i-1 * FIXED_i * RotZ(q_i) * TransZ(d_i): its rotation is R_{i-1} R_F,i RotZ(q_i), its
# origin p_{i-1} + R_{i-1} (p_F,i + d_i z_F,i).
_RF = _FIXED[:, :3, :3]
_LOC = _FIXED[:, :3, 3] + DH_D[:, None] * _RF[:, :, 2]


def fk_frames(q: np.ndarray, tool: Optional[np.ndarray] = None):
    """Joint frames of a batch. q: (B, 7). Returns (axes (B, 7, 3), origins (B, 7, 3), T_tcp (B, 4, 4)),
    axes/origins of each joint's z axis in the base frame; T_tcp = flange (* tool)."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    b = len(q)
    r = np.broadcast_to(np.eye(3), (b, 3, 3))
    p = np.zeros((b, 3))
    axes = np.empty((b, 7, 3))
    origins = np.empty((b, 7, 3))
    c, s = np.cos(q), np.sin(q)
    for i in range(7):
        x, y, z = r @ _RF[i, :, 0], r @ _RF[i, :, 1], r @ _RF[i, :, 2]  # (B, 3) each
        p = p + r @ _LOC[i]
        ci, si = c[:, i, None], s[:, i, None]
        r = np.stack([ci * x + si * y, -si * x + ci * y, z], -1)
        axes[:, i] = z
        origins[:, i] = p
    t = np.zeros((b, 4, 4))
    t[:, :3, :3] = r
    t[:, :3, 3] = p + r[:, :, 2] * FLANGE_D
    t[:, 3, 3] = 1.0
    if tool is not None:
        t = t @ tool
    return axes, origins, t


def fk(q: np.ndarray, tool: Optional[np.ndarray] = None) -> np.ndarray:
    """TCP pose(s): (4, 4) for one q of shape (7,), (B, 4, 4) for (B, 7)."""
    single = np.ndim(q) == 1
    t = fk_frames(q, tool)[2]
    return t[0] if single else t


def jacobian(q: np.ndarray, tool: Optional[np.ndarray] = None):
    """(J (B, 6, 7) linear rows first, base frame, at the TCP; T_tcp (B, 4, 4))."""
    axes, origins, t = fk_frames(q, tool)
    jv = cross(axes, t[:, None, :3, 3] - origins)
    return np.concatenate([jv.transpose(0, 2, 1), axes.transpose(0, 2, 1)], axis=1), t


def _pose_error(t, pt, rt):
    """Position and rotation (axis-angle-like) errors toward full target poses, and the Jacobian rows."""
    ep = pt - t[:, :3, 3]
    eo = 0.5 * (cross(t[:, :3, 0], rt[:, :, 0]) + cross(t[:, :3, 1], rt[:, :, 1]) + cross(t[:, :3, 2], rt[:, :, 2]))
    return ep, eo, None


def _axis_error(t, pt, at):
    """Errors toward a TCP position and approach axis, roll free: the angular rows are projected off
    the tool z axis (a rotation about it changes nothing)."""
    ep = pt - t[:, :3, 3]
    z = t[:, :3, 2]
    eo = cross(z, at)
    projector = np.eye(3) - z[:, :, None] * z[:, None, :]
    return ep, eo, projector


def _dls(error, targets_p, targets_r, seeds, tool, iterations, damping):
    """Damped least squares on a batch, clamped to the joint limits; stops each row once its position
    error < 0.1 mm and its angular error < 1e-3 rad. Returns (q, converged)."""
    q = np.clip(np.array(seeds, dtype=float), Q_MIN, Q_MAX)
    active = np.arange(len(q))
    converged = np.zeros(len(q), bool)
    for it in range(iterations + 1):
        if not len(active):
            break
        j, t = jacobian(q[active], tool)
        ep, eo, projector = error(t, targets_p[active], targets_r[active])
        done = (np.linalg.norm(ep, axis=1) < 1e-4) & (np.linalg.norm(eo, axis=1) < 1e-3)
        converged[active[done]] = True
        keep = ~done
        active, j, ep, eo = active[keep], j[keep], ep[keep], eo[keep]
        if not len(active) or it == iterations:
            break
        if projector is not None:
            j = np.concatenate([j[:, :3], projector[keep] @ j[:, 3:]], axis=1)
        err = np.clip(np.concatenate([ep, eo], axis=1), -0.1, 0.1)
        jjt = j @ j.transpose(0, 2, 1) + damping**2 * np.eye(6)
        dq = (j.transpose(0, 2, 1) @ np.linalg.solve(jjt, err[:, :, None]))[:, :, 0]
        q[active] = np.clip(q[active] + dq, Q_MIN, Q_MAX)
    return q, converged


def solve_poses(targets: np.ndarray, seeds: np.ndarray, tool: Optional[np.ndarray] = None,
                iterations: int = 60, damping: float = 0.02):
    """Batched IK for full TCP poses. targets (B, 4, 4), seeds (B, 7). Returns (q (B, 7),
    converged (B,): position < 0.1 mm and rotation < 1e-3 rad)."""
    return _dls(_pose_error, targets[:, :3, 3], targets[:, :3, :3], seeds, tool, iterations, damping)


def solve_axes(points: np.ndarray, axes: np.ndarray, seeds: np.ndarray, tool: Optional[np.ndarray] = None,
               iterations: int = 60, damping: float = 0.02):
    """Batched IK for TCP positions (B, 3) with the tool z along unit axes (B, 3), roll free."""
    return _dls(_axis_error, points, axes, seeds, tool, iterations, damping)


def diverse_seeds(point: np.ndarray, count: int = 8) -> np.ndarray:
    """`count` seed configurations spread over the arm's postures, J1 turned toward `point` (base
    frame): the ready pose, elbow more and less bent, the wrist flipped, J7 turned."""
    yaw = float(np.arctan2(point[1], point[0]))
    variants = [
        (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785),
        (0.0, 0.2, 0.0, -1.6, 0.0, 1.9, 0.785),
        (0.0, -0.3, 0.0, -2.0, 0.0, 2.6, 0.785),
        (0.0, 0.5, 0.0, -1.2, 0.0, 3.0, -0.785),
        (0.0, -0.5, 0.8, -2.3, -0.8, 1.2, 2.0),
        (0.0, 0.3, -0.8, -1.5, 0.8, 1.5, -2.0),
        (0.0, -0.8, 0.0, -2.8, 0.0, 0.8, 0.0),
        (0.0, 0.6, 0.0, -0.7, 0.0, 1.2, 0.785),
        (0.0, 0.0, 1.5, -1.8, -1.5, 2.0, 0.785),
        (0.0, 0.0, -1.5, -1.8, 1.5, 2.0, 0.785),
        (0.0, 0.9, 0.0, -1.9, 0.0, 3.4, 0.785),
        (0.0, -0.2, 0.0, -2.6, 2.0, 1.0, -0.785),
    ]
    seeds = np.array(variants[:count], dtype=float)
    seeds[:, 0] += yaw
    return np.clip(seeds, Q_MIN, Q_MAX)


@dataclass
class CellReach:
    """One cell's verdict: reachable within alpha, the best residuals over the seeds tried."""

    reachable: bool
    position_error: float  # m, of the best seed
    tilt: float  # rad, angle between the tool z and -normal of the best seed
    q: np.ndarray
    seeds_tried: int


_FLANGE = np.eye(4)
_FLANGE[2, 3] = FLANGE_D


def fk_single(q: np.ndarray, tool: np.ndarray):
    """One configuration, fast: (axes (7, 3), origins (7, 3), T_tcp (4, 4))."""
    t = np.eye(4)
    axes, origins = np.empty((7, 3)), np.empty((7, 3))
    for i in range(7):
        c, s = np.cos(q[i]), np.sin(q[i])
        t = t @ _FIXED[i] @ np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, DH_D[i]], [0, 0, 0, 1.0]])
        axes[i], origins[i] = t[:3, 2], t[:3, 3]
    return axes, origins, t @ _FLANGE @ tool


def _cell_residuals(q, target, axis, cos_alpha, tool, w_angle):
    axes, origins, t = fk_single(q, tool)
    p, z = t[:3, 3], t[:3, 2]
    cos_tilt = float(z @ axis)
    excess = cos_alpha - cos_tilt
    res = np.concatenate([p - target, [w_angle * max(excess, 0.0)]])
    jac = np.zeros((4, 7))
    jac[:3] = np.cross(axes, p - origins).T
    if excess > 0:  # d(cos_tilt)/dq_i = axis . (w_i x z)
        jac[3] = -w_angle * (np.cross(axes, z) @ axis)
    return res, jac


def reach_cell(point: np.ndarray, normal: np.ndarray, offset: float, alpha: float,
               tool: Optional[np.ndarray] = None, seeds: Optional[Sequence[np.ndarray]] = None,
               n_seeds: int = 8) -> CellReach:
    """Whether a TCP at point + offset * normal with its z axis within alpha of -normal (roll
    free) is reachable within the joint limits: bounded least squares (scipy) from `n_seeds`
    diverse seeds, stopping at the first that succeeds (position < 0.1 mm, tilt <= alpha)."""
    tool = default_tool() if tool is None else tool
    normal = np.asarray(normal, float) / np.linalg.norm(normal)
    target = np.asarray(point, float) + offset * normal
    axis = -normal
    cos_alpha = np.cos(alpha * (1 - 1e-6))
    seeds = diverse_seeds(target, n_seeds) if seeds is None else np.atleast_2d(seeds)
    best = None
    lo, hi = Q_MIN + 1e-9, Q_MAX - 1e-9
    for i, seed in enumerate(seeds):
        cache = {}

        def fun(q):
            cache["rj"] = _cell_residuals(q, target, axis, cos_alpha, tool, 1.0)
            cache["q"] = q.copy()
            return cache["rj"][0]

        def jac(q):
            if "q" not in cache or not np.array_equal(cache["q"], q):
                fun(q)
            return cache["rj"][1]

        sol = least_squares(fun, np.clip(seed, lo, hi), jac=jac, bounds=(Q_MIN, Q_MAX), method="trf",
                            xtol=1e-9, ftol=1e-12, gtol=1e-10, max_nfev=80)
        t = fk_single(sol.x, tool)[2]
        err = float(np.linalg.norm(t[:3, 3] - target))
        tilt = float(np.arccos(np.clip(t[:3, 2] @ axis, -1.0, 1.0)))
        ok = err < 1e-4 and tilt <= alpha + 1e-9
        cand = CellReach(ok, err, tilt, sol.x, i + 1)
        if best is None or (ok, -err) > (best.reachable, -best.position_error):
            best = cand
        if ok:
            break
    best.seeds_tried = i + 1
    return best


def tilted_axes(axis: np.ndarray, tilt: float, count: int, reference: Optional[np.ndarray] = None) -> np.ndarray:
    """`count` unit vectors at angle `tilt` from the unit `axis`, evenly around it (count, 3); the
    first lies in the plane of axis and `reference` (default: the world axis least parallel)."""
    axis = np.asarray(axis, float)
    if reference is None:
        reference = np.eye(3)[int(np.argmin(np.abs(axis)))]
    e1 = reference - (reference @ axis) * axis
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    phi = 2 * np.pi * np.arange(count) / count
    ring = np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2
    return np.cos(tilt) * axis + np.sin(tilt) * ring


def reach_cells(points: np.ndarray, normals: np.ndarray, offset: float, alpha: float,
                tool: Optional[np.ndarray] = None, n_seeds: int = 8, lsq_seeds: int = 4) -> list:
    """The CellReach of every row of points/normals (base frame). Batched solves from `n_seeds`
    diverse seeds with the tool exactly on -normal, then on a ring at 0.9 alpha, settle most cells
    (each verified by fk); reach_cell's bounded least squares (tilt within alpha free) from the
    first `lsq_seeds` of them decides the rest."""
    tool = default_tool() if tool is None else tool
    points, normals = np.asarray(points, float), np.asarray(normals, float)
    normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    targets = points + offset * normals
    found: dict = {}
    for tilt, ring in ((0.0, 1), (0.9 * alpha, 8)):
        todo = np.array([i for i in range(len(points)) if i not in found], dtype=int)
        if not len(todo):
            break
        axes = np.concatenate([tilted_axes(-normals[i], tilt, ring) for i in todo])  # (len(todo) * ring, 3)
        cell = np.repeat(todo, ring)
        seeds = np.concatenate([diverse_seeds(targets[i], n_seeds) for i in cell])
        rows = np.repeat(np.arange(len(cell)), n_seeds)
        q, ok = solve_axes(targets[cell[rows]], axes[rows], seeds, tool)
        for r in np.flatnonzero(ok):
            i = int(cell[rows[r]])
            if i in found:
                continue
            t = fk_single(q[r], tool)[2]
            err = float(np.linalg.norm(t[:3, 3] - targets[i]))
            tilt_q = float(np.arccos(np.clip(-t[:3, 2] @ normals[i], -1.0, 1.0)))
            if err < 1e-4 and tilt_q <= alpha:
                found[i] = CellReach(True, err, tilt_q, q[r], int(r % n_seeds) + 1)
    return [found[i] if i in found else reach_cell(points[i], normals[i], offset, alpha, tool, n_seeds=lsq_seeds)
            for i in range(len(points))]
