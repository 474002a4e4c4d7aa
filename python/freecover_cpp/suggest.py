"""Suggest the surface type and S_f for a mesh: fit SoT, SoR and SoTR, score each, propose a frame.

Every fit gets two figures. The score is what the C++ uv map judges a type by (its "does not look
like a ..." warning): the area-weighted mean angle, in degrees, between the surface normals and the
planes that contain the sweep direction (0 on a perfect surface of the type); the normals are
smoothed over their one-ring twice first, so that a scan's jitter of a few degrees per face does not
swamp it. The spread ranks the types: how far the sections C differ from one another, in metres
(SoT: distance of each point, projected along A, from C_0; SoR: spread of the radius at each height;
SoTR: spread of the offset from U at each height). Normals alone cannot rank them: a plane wall is
a SoTR about any direction in it, and a SoR about an axis far away.

- **SoT**: the sweep direction A is the direction most perpendicular to all the normals, the
  eigenvector of the smallest eigenvalue of sum(area n n^T).
- **SoR**: the normal lines of a surface of rotation all meet its axis. In Pluecker coordinates a
  normal line (n, p x n) meets the axis (a, a_bar) when a . (p x n) + a_bar . n = 0: the axis is the
  least-squares solution with |a| = 1 (a 3x3 eigenproblem after eliminating a_bar).
- **SoTR**: the normal at every point lies in the plane P through it, perpendicular to the guide
  curve U. For a candidate plane normal A (the SoT direction, the SoR axis, the principal axes of the
  vertices) U is the section of the mesh at 10 % of the height along A and each face is scored
  against U's tangent at its foot; the best candidate is refined by a small search over tilts.

S_f follows INTERFACES.md "Where curve C_0 lies": SoT, C_0 is the section at mid-height, v = 0 at the
end with the smallest x; SoR, the origin on the axis at the part's lowest point along it, +x at the
start of the angular range of a partial revolution; SoTR, the origin on U one cell (1 cm) in from an
end, +y along U. Near-ties go to the simpler type (SoT, then SoR, then SoTR), see TIE_MARGIN.
"""

from __future__ import annotations

import dataclasses
import math
from typing import List, Optional

import numpy as np
import scipy.sparse
import scipy.spatial

#: A more general type must bring the sections closer together by this fraction of the part's
#: bounding-box diagonal to be preferred over a simpler one (a cylinder is a SoT and a SoR).
TIE_MARGIN = 0.001
#: The SoTR search scores at most this many faces (a deterministic subsample of a large mesh).
MAX_SCORED_FACES = 4000
#: Directions tried for the normal of U's plane, spread evenly over a hemisphere (about 15 deg apart).
SOTR_DIRECTIONS = 60
TYPES = ("SoT", "SoR", "SoTR")


@dataclasses.dataclass
class Fit:
    """One surface type fitted to the mesh: S_f (4x4, metres, mesh frame) and its score."""

    type: str
    frame: np.ndarray
    score_deg: float  #: area-weighted mean angle of the normals out of the sweep planes (0 = perfect)
    axis: np.ndarray  #: unit: SoT sweep direction, SoR axis direction, SoTR normal of the plane of U
    spread_m: float = 0.0  #: how far the sections C differ from one another (0 = perfect), metres

    def rpy_deg(self) -> List[float]:
        """URDF roll-pitch-yaw of the frame's rotation (R = Rz(yaw) Ry(pitch) Rx(roll)), degrees."""
        r = self.frame[:3, :3]
        pitch = -math.asin(max(-1.0, min(1.0, r[2, 0])))
        roll = math.atan2(r[2, 1], r[2, 2])
        yaw = math.atan2(r[1, 0], r[0, 0])
        return [math.degrees(a) for a in (roll, pitch, yaw)]


class _Surface:
    """Face centroids, areas and smoothed unit normals of a mesh (metres)."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray):
        self.vertices = np.asarray(vertices, dtype=np.float64)
        self.faces = np.asarray(faces)
        tri = self.vertices[self.faces]
        cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        self.area = 0.5 * np.linalg.norm(cross, axis=1)
        self.centroid = tri.mean(axis=1)
        n = len(self.vertices)
        incidence = scipy.sparse.csr_matrix(
            (np.ones(self.faces.size), (self.faces.reshape(-1), np.repeat(np.arange(len(self.faces)), 3))),
            shape=(n, len(self.faces)),
        )
        vertex_normal = incidence @ cross  # area-weighted
        for _ in range(2):  # one-ring averages: face normal <- its corners <- their faces
            face_normal = _unit(incidence.T @ _unit(vertex_normal))
            vertex_normal = incidence @ (face_normal * self.area[:, None])
        self.normal = _unit(incidence.T @ _unit(vertex_normal))

    def deviation_deg(self, plane_normal: np.ndarray, mask=slice(None)) -> float:
        """Area-weighted mean asin |n . d| over faces, d = per-face unit sweep direction (or one vector)."""
        s = np.abs(np.einsum("ij,ij->i", self.normal[mask], np.broadcast_to(plane_normal, self.normal[mask].shape)))
        area = self.area[mask]
        return math.degrees(float((area * np.arcsin(np.clip(s, 0.0, 1.0))).sum() / area.sum()))


def _banded_spread(value: np.ndarray, height: np.ndarray, weight: np.ndarray, bands: int = 100) -> float:
    """Weighted mean |value - its band's mean| over height bands: 0 when value depends on height only."""
    band = np.floor((height - height.min()) / max(float(np.ptp(height)), 1e-12) * bands).astype(int)
    total = 0.0
    for b in np.unique(band):
        inside = band == b
        mean = np.average(value[inside], weights=weight[inside])
        total += float((weight[inside] * np.abs(value[inside] - mean)).sum())
    return total / float(weight.sum())


def _unit(x: np.ndarray) -> np.ndarray:
    norm = np.linalg.norm(x, axis=-1, keepdims=True)
    return x / np.where(norm > 0.0, norm, 1.0)


def _canonical(d: np.ndarray) -> np.ndarray:
    """d with its largest component positive (a deterministic sign)."""
    d = d / np.linalg.norm(d)
    return d if d[np.argmax(np.abs(d))] > 0 else -d


def _frame(x: np.ndarray, y: np.ndarray, z: np.ndarray, origin: np.ndarray) -> np.ndarray:
    t = np.eye(4)
    t[:3, 0], t[:3, 1], t[:3, 2], t[:3, 3] = x, y, z, origin
    return t


def _perpendicular(z: np.ndarray, points: np.ndarray) -> np.ndarray:
    """The direction perpendicular to z along which the points spread most."""
    flat = points - points.mean(axis=0)
    flat = flat - np.outer(flat @ z, z)
    _, _, vt = np.linalg.svd(flat[:: max(1, len(flat) // 20000)], full_matrices=False)
    x = vt[0] - (vt[0] @ z) * z
    return _canonical(x)


def fit_sot(s: _Surface) -> Fit:
    m = (s.normal * s.area[:, None]).T @ s.normal
    a = _canonical(np.linalg.eigh(m)[1][:, 0])
    x = _perpendicular(a, s.vertices)
    y = np.cross(a, x)
    local = s.vertices @ np.column_stack([x, y, a])
    lo, hi = local.min(axis=0), local.max(axis=0)
    mean = local.mean(axis=0)
    origin_local = np.array([lo[0], mean[1], 0.5 * (lo[2] + hi[2])])
    origin = np.column_stack([x, y, a]) @ origin_local
    # Every section is C_0 moved along A: each point lies on C_0 once projected along A.
    mid, direction = _section_segments(s, a, origin @ a)
    spread = math.inf
    if len(mid):
        flat = lambda p: p - np.outer(p @ a, a)  # noqa: E731
        _, foot = scipy.spatial.cKDTree(flat(mid)).query(flat(s.centroid))
        across = _unit(np.cross(a, direction[foot]))  # off the nearest piece of C_0, not along it
        distance = np.abs(np.einsum("ij,ij->i", flat(s.centroid) - flat(mid)[foot], across))
        spread = float((s.area * distance).sum() / s.area.sum())
    return Fit("SoT", _frame(x, y, a, origin), s.deviation_deg(a), a, spread)


def fit_sor(s: _Surface) -> Fit:
    centre = s.centroid.mean(axis=0)
    p = s.centroid - centre
    lines = np.hstack([np.cross(p, s.normal), s.normal])
    m = (lines * s.area[:, None]).T @ lines
    a_block, b_block, c_block = m[:3, :3], m[:3, 3:], m[3:, 3:]
    c_inv = np.linalg.pinv(c_block)
    a = _canonical(np.linalg.eigh(a_block - b_block @ c_inv @ b_block.T)[1][:, 0])
    a_bar = -c_inv @ b_block.T @ a
    point = np.cross(a, a_bar) + centre  # the axis point nearest the centroid
    radial = s.centroid - point
    phi_hat = _unit(np.cross(a, radial))
    score = s.deviation_deg(phi_hat)
    heights = (s.vertices - point) @ a
    origin = point + heights.min() * a
    x = _start_of_revolution(s.vertices - origin, a)
    # Every section is the same profile turned about the axis: the radius depends on the height only.
    height = radial @ a
    radius = np.linalg.norm(radial - np.outer(height, a), axis=1)
    spread = _banded_spread(radius, height, s.area)
    return Fit("SoR", _frame(x, np.cross(a, x), a, origin), score, a, spread)


def _start_of_revolution(relative: np.ndarray, a: np.ndarray) -> np.ndarray:
    """+x of a SoR frame: where the angular range begins (after its widest gap), or any direction for a
    full revolution (no gap wider than 5 deg)."""
    x0 = _perpendicular(a, relative)
    y0 = np.cross(a, x0)
    phi = np.sort(np.arctan2(relative @ y0, relative @ x0))
    radius = np.linalg.norm(relative - np.outer(relative @ a, a), axis=1)
    if len(phi) < 2 or radius.max() <= 0.0:
        return x0
    gaps = np.diff(np.concatenate([phi, [phi[0] + 2 * math.pi]]))
    widest = int(np.argmax(gaps))
    if gaps[widest] < math.radians(5.0):
        return x0
    start = phi[(widest + 1) % len(phi)] - 1e-9  # the first vertex after the gap lies at phi = 0+
    return math.cos(start) * x0 + math.sin(start) * y0


def _section(vertices: np.ndarray, faces: np.ndarray, normal: np.ndarray, offset: float) -> List[np.ndarray]:
    """The section of the mesh by {x : normal . x = offset}: its polylines (K, 3), longest first."""
    h = vertices @ normal - offset
    h = np.where(h == 0.0, 1e-300, h)
    hf = h[faces]
    crossing = (hf > 0).sum(axis=1)
    cut = np.nonzero((crossing == 1) | (crossing == 2))[0]
    ends = []
    for c in range(3):
        a, b = faces[cut, c], faces[cut, (c + 1) % 3]
        ends.append((a, b, (h[a] > 0) != (h[b] > 0)))
    points, keys = [], []
    for a, b, mask in ends:
        with np.errstate(divide="ignore", invalid="ignore"):  # edges not crossed: masked by the key
            t = h[a] / (h[a] - h[b])
            points.append(vertices[a] + t[:, None] * (vertices[b] - vertices[a]))
        keys.append(np.where(mask, np.minimum(a, b).astype(np.int64) * len(vertices) + np.maximum(a, b), -1))
    keys, points = np.stack(keys, axis=1), np.stack(points, axis=1)
    segments = [(keys[i][keys[i] >= 0], points[i][keys[i] >= 0]) for i in range(len(cut))]
    by_key = {}
    for s, (k, _) in enumerate(segments):
        for key in k:
            by_key.setdefault(int(key), []).append(s)
    used = np.zeros(len(segments), bool)
    lines = []
    for first in range(len(segments)):
        if used[first] or len(segments[first][0]) != 2:
            continue
        chain = [first]
        used[first] = True
        for direction in (1, 0):  # grow from the segment's second end, then its first
            s, key = first, int(segments[first][0][direction])
            while True:
                nxt = [t for t in by_key.get(key, []) if not used[t] and len(segments[t][0]) == 2]
                if not nxt:
                    break
                s = nxt[0]
                used[s] = True
                chain.append(s) if direction == 1 else chain.insert(0, s)
                k = segments[s][0]
                key = int(k[1] if k[0] == key else k[0])
        pts = _chain_points(chain, segments)
        lines.append(pts)
    lines.sort(key=lambda p: -np.linalg.norm(np.diff(p, axis=0), axis=1).sum())
    return lines


def _chain_points(chain: List[int], segments) -> np.ndarray:
    """The points of a chain of segments that share edge keys, in order."""
    if len(chain) == 1:
        return segments[chain[0]][1]
    out = []
    for i, s in enumerate(chain):
        k, p = segments[s]
        if i + 1 < len(chain):
            shared = set(int(x) for x in segments[chain[i + 1]][0])
            order = [0, 1] if int(k[1]) in shared else [1, 0]
        else:
            shared = set(int(x) for x in segments[chain[i - 1]][0])
            order = [0, 1] if int(k[0]) in shared else [1, 0]
        if i == 0:
            out.append(p[order[0]])
        out.append(p[order[1]])
    return np.asarray(out)


def _section_segments(s: _Surface, a: np.ndarray, offset: float):
    """Midpoints (K, 3) and unit directions (K, 3) of the section's pieces inside each face."""
    h = s.vertices @ a - offset
    hf = h[s.faces] > 0
    cut = np.nonzero(hf.any(axis=1) & ~hf.all(axis=1))[0]
    ends = []
    for c in range(3):  # the crossing points of each face's edges, NaN where an edge is not crossed
        i, j = s.faces[cut, c], s.faces[cut, (c + 1) % 3]
        with np.errstate(divide="ignore", invalid="ignore"):  # edges not crossed: NaN, masked below
            t = h[i] / (h[i] - h[j])
            p = s.vertices[i] + t[:, None] * (s.vertices[j] - s.vertices[i])
        ends.append(np.where((hf[cut, c] != hf[cut, (c + 1) % 3])[:, None], p, np.nan))
    ends = np.stack(ends, axis=1)  # (K, 3 edges, 3)
    order = np.argsort(np.isnan(ends[:, :, 0]), axis=1, kind="stable")[:, :2]
    first = np.take_along_axis(ends, order[:, :1, None], axis=1)[:, 0]
    second = np.take_along_axis(ends, order[:, 1:, None], axis=1)[:, 0]
    return 0.5 * (first + second), _unit(second - first)


def _sotr_score(s: _Surface, a: np.ndarray, mask) -> Optional[tuple]:
    """(profile spread, score) of a SoTR whose U lies in a plane of normal a at 10 % of the height, or
    None when that plane misses the part. The tangent of U near each face's foot is the main direction
    of the 8 nearest section pieces (sign-free), so the zig-zag of a scan's section averages out.

    The normals alone cannot tell the plane of U: a plane wall is a SoTR about any normal in it. What
    does is that every section C is the same curve: at a given height, every point lies as far from U
    (its offset rho). The spread is the area-weighted spread of |rho| within height bands, metres."""
    heights = s.vertices @ a
    offset = heights.min() + 0.1 * (heights.max() - heights.min())
    mid, direction = _section_segments(s, a, offset)
    if len(mid) < 8:
        return None
    flat = lambda p: p - np.outer(p @ a, a)  # noqa: E731  (onto U's plane)
    tree = scipy.spatial.cKDTree(flat(mid), balanced_tree=False)
    _, near = tree.query(flat(mid), k=8)
    d = flat(direction)[near]  # (K, 8, 3)
    tangent = np.linalg.eigh(np.einsum("kni,knj->kij", d, d))[1][:, :, -1]
    q = flat(s.centroid[mask])
    _, foot = tree.query(q)
    across = _unit(np.cross(a, tangent[foot]))
    rho = np.abs(np.einsum("ij,ij->i", q - flat(mid)[foot], across))
    # 20 bands, not 100: thin bands along a wrong plane would each hold one short stretch of the part.
    return _banded_spread(rho, s.centroid[mask] @ a, s.area[mask], 20), s.deviation_deg(tangent[foot], mask)


def _sotr_frame(s: _Surface, a: np.ndarray) -> Optional[np.ndarray]:
    """S_f of a SoTR with U in the plane of normal a at 10 % of the height: origin on U 1 cm in from
    an end of U (or a tenth of U on a short part), +y along U."""
    heights = s.vertices @ a
    offset = heights.min() + 0.1 * (heights.max() - heights.min())
    sections = _section(s.vertices, s.faces, a, offset)
    if not sections or len(sections[0]) < 3:
        return None
    u = sections[0] - np.outer(sections[0] @ a, a)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(u, axis=0), axis=1))])
    at = min(0.01, 0.1 * arc[-1])
    i = int(np.clip(np.searchsorted(arc, at), 1, len(u) - 1))
    # The tangent over a window of U, not one segment: a scan's section zig-zags at the edge scale.
    window = np.searchsorted(arc, [max(0.0, at - 0.01), min(arc[-1], at + 0.01)])
    y = _unit(u[min(window[1], len(u) - 1)] - u[max(window[0] - 1, 0)])
    origin = u[i - 1] + (at - arc[i - 1]) / max(arc[i] - arc[i - 1], 1e-300) * (u[i] - u[i - 1]) + offset * a
    return _frame(np.cross(y, a), y, a, origin)


def fit_sotr(s: _Surface, candidates: List[np.ndarray]) -> Optional[Fit]:
    """The plane of U whose sections are most alike (see _sotr_score), refined by a search over tilts."""
    step = max(1, len(s.faces) // MAX_SCORED_FACES)
    mask = np.arange(0, len(s.faces), step)
    best = None
    for a in candidates:
        got = _sotr_score(s, _canonical(a), mask)
        if got is not None and (best is None or got[0] < best[0][0]):
            best = (got, _canonical(a))
    if best is None:
        return None
    got, a = best
    for tilt in (8.0, 4.0, 2.0, 1.0, 0.5, 0.25):  # coordinate search over tilts about two perpendicular axes
        e1 = _perpendicular(a, s.vertices)
        for axis in (e1, np.cross(a, e1)):
            for sign in (1, -1):
                turned = _canonical(_rotate(a, axis, sign * math.radians(tilt)))
                trial = _sotr_score(s, turned, mask)
                if trial is not None and trial[0] < got[0]:
                    got, a = trial, turned
                    break
    frame = _sotr_frame(s, a)
    return Fit("SoTR", frame, got[1], a, got[0]) if frame is not None else None


def _hemisphere(count: int) -> List[np.ndarray]:
    """`count` unit vectors spread evenly over the hemisphere z >= 0 (a Fibonacci lattice)."""
    i = np.arange(count) + 0.5
    z = 1.0 - i / count
    phi = math.pi * (3.0 - math.sqrt(5.0)) * i
    r = np.sqrt(1.0 - z * z)
    return list(np.column_stack([r * np.cos(phi), r * np.sin(phi), z]))


def _rotate(v: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    axis = axis / np.linalg.norm(axis)
    return v * math.cos(angle) + np.cross(axis, v) * math.sin(angle) + axis * (axis @ v) * (1 - math.cos(angle))


def suggest(mesh) -> List[Fit]:
    """Fits of SoT, SoR and SoTR to a mesh (metres), best first (simpler types win near-ties)."""
    s = _Surface(mesh.vertices, mesh.faces)
    fits = [fit_sot(s), fit_sor(s)]
    spread = s.vertices - s.vertices.mean(axis=0)
    principal = list(np.linalg.svd(spread[:: max(1, len(spread) // 20000)], full_matrices=False)[2])
    # Candidates for the normal of U's plane: the other fits' axes, the principal axes of the
    # vertices and the mesh's own axes (scans and CAD parts are often stored upright).
    sotr = fit_sotr(s, [fits[0].axis, fits[1].axis] + principal + list(np.eye(3)) + _hemisphere(SOTR_DIRECTIONS))
    if sotr is not None:
        fits.append(sotr)
    rank = {t: i for i, t in enumerate(TYPES)}
    margin = TIE_MARGIN * float(np.linalg.norm(np.ptp(s.vertices, axis=0)))
    return sorted(fits, key=lambda f: (f.spread_m + margin * rank[f.type]))


def describe(fits: List[Fit], scale: float) -> List[str]:
    """Lines for the CLI: one per type (score, spread, axis, S_f in mesh units and rpy_deg), then the best."""
    lines = []
    for fit in fits:
        xyz = ", ".join(f"{c / scale:.4g}" for c in fit.frame[:3, 3])
        rpy = ", ".join(f"{a:.3f}" for a in fit.rpy_deg())
        axis = ", ".join(f"{c:.4f}" for c in fit.axis)
        lines.append(
            f"{fit.type:<4}  score {fit.score_deg:6.2f} deg  spread {1e3 * fit.spread_m:8.2f} mm  axis ({axis})  "
            f"frame: {{xyz: [{xyz}], rpy_deg: [{rpy}]}}"
        )
    lines.append(f"best: {fits[0].type}")
    return lines


def job_stub(fit: Fit, mesh_file: str, units: str, scale: float) -> str:
    """A job.yaml that `check` accepts: the mesh, the suggested surface, the defaults for the rest."""
    xyz = ", ".join(f"{c / scale:.6g}" for c in fit.frame[:3, 3])
    rpy = ", ".join(f"{a:.4f}" for a in fit.rpy_deg())
    return (
        f"# Written by `python -m freecover_cpp suggest`: {fit.type} fits best (score {fit.score_deg:.2f} deg,\n"
        f"# spread {1e3 * fit.spread_m:.2f} mm). Check mesh.pose (the part in the robot base frame) and the task.\n"
        f"mesh:\n  file: {mesh_file}\n  units: {units}\n  pose: {{xyz: [0.5, 0.0, 0.1], rpy_deg: [0, 0, 0]}}\n"
        f"surface:\n  type: {fit.type}\n  frame: {{xyz: [{xyz}], rpy_deg: [{rpy}]}}\n  tool_side: auto\n"
        f"robot:\n  model: panda\n"
        f"task:\n  offset: 0.10\n  max_angle_deg: 10\n  cell: [0.01, 0.01]\n"
        f"  pattern: {{kind: raster, spacing: 0.03, direction_deg: auto}}\n  speed: 0.10\n"
    )
