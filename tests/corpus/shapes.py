"""Clean surfaces of the three types the planner maps, generated here (not the bundled examples).

Each shape is a parametric patch x(s, t), (s, t) in [0, 1]^2, sampled on a vertex grid and
triangulated regularly or irregularly (interior vertices jittered in (s, t), random diagonals, a
non-uniform density), with optional Gaussian noise along the vertex normals. Vertices stay on the
patch before noise, boundary vertices on its boundary. Everything is deterministic from a seed.

Frames and units: metres, the mesh frame. `frame` is S_f (4x4, mesh frame) placed as INTERFACES.md's
"Where curve C_0 lies" says. The faces are wound so that their normals point to the working side
(job: tool_side: normals); `facing` is the area-weighted mean working normal and `up` the axis the
sweep runs along (both unit, mesh frame), which the placements use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Dict, Tuple

import numpy as np


@dataclass(frozen=True)
class Shape:
    name: str
    surface_type: str  # SoT | SoR | SoTR
    vertices: np.ndarray  # (N, 3) m, mesh frame
    faces: np.ndarray  # (M, 3), wound toward the working side
    frame: np.ndarray  # S_f, 4x4, mesh frame
    facing: np.ndarray  # mean working-side normal (unit, mesh frame)
    up: np.ndarray  # the sweep / axis direction (unit, mesh frame)


@dataclass(frozen=True)
class Triangulation:
    """How the patch is cut into triangles. rows x cols quads over (s, t); `jitter` moves interior
    vertices by up to that fraction of a quad; `flip` is the share of quads with the other diagonal;
    `warp` in [0, 0.8) makes the density vary by (1 + warp) / (1 - warp) across the patch."""

    rows: int = 16
    cols: int = 24
    jitter: float = 0.0
    flip: float = 0.0
    warp: float = 0.0

    @property
    def regular(self) -> bool:
        return self.jitter == 0 and self.flip == 0 and self.warp == 0


REGULAR = Triangulation()
IRREGULAR = Triangulation(rows=13, cols=29, jitter=0.35, flip=0.5, warp=0.6)


def translation(x: float, y: float, z: float) -> np.ndarray:
    t = np.eye(4)
    t[:3, 3] = (x, y, z)
    return t


# --- parametric patches: (s, t) arrays -> (..., 3) points -----------------------------------------
# SoT: t runs along C_0 (the section at height z = 0), s up the sweep (+z of S_f).


def wavy_panel(s, t, width=0.36, height=0.26, amplitude=0.018, wavelength=0.24):
    """A panel in the y-z plane, sine waves across y; working side -x."""
    y = (t - 0.5) * width
    z = s * height
    x = amplitude * np.sin(2 * np.pi * (y + width / 2) / wavelength)
    return np.stack([x, y, z], -1)


def bulged_panel(s, t, width=0.32, height=0.25, bulge=0.03):
    """A panel bulging toward its working side (-x) most in the middle."""
    y = (t - 0.5) * width
    z = s * height
    x = -bulge * (1 - (2 * y / width) ** 2) * (0.6 + 0.4 * np.sin(np.pi * s))
    return np.stack([x, y, z], -1)


def concave_trough(s, t, width=0.30, height=0.22, depth=0.04):
    """A trough whose middle lies deeper (+x) than its edges, seen from the working side -x
    (radius of curvature about 0.28 m, above the 0.10 m standoff)."""
    y = (t - 0.5) * width
    z = s * height
    x = depth * (1 - (2 * y / width) ** 2)
    return np.stack([x, y, z], -1)


# SoR: t runs round the axis (phi from 0), s up the axis (z of S_f).


def half_bell(s, t, height=0.24, sweep_deg=180.0):
    """Outer side of half a bell: wide mouth at z = 0, narrowing to a crown."""
    z = s * height
    r = 0.07 + 0.08 * (1 - s) ** 2
    phi = np.radians(sweep_deg) * t
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], -1)


def vase_segment(s, t, height=0.28, sweep_deg=130.0):
    """Outer side of a vase's front: belly, a gentle neck, a flared lip."""
    z = s * height
    r = 0.085 + 0.02 * np.sin(np.pi * s * 1.2) - 0.012 * s
    phi = np.radians(sweep_deg) * t
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], -1)


def cone_segment(s, t, height=0.25, sweep_deg=110.0):
    """Outer side of a frustum sector, radius 0.17 m at the bottom, 0.08 m at the top."""
    z = s * height
    r = 0.17 - 0.09 * s
    phi = np.radians(sweep_deg) * t
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], -1)


# SoTR: t runs along U (the section at z = 0), starting at S_f's origin toward +y; s up (z).


def _l_curve(a, leg, radius):
    """Point and unit tangent at arc length a along an L: up x = 0 from y = -(leg + radius), a quarter
    arc of `radius` turning toward -x, then out along -x."""
    arc = np.pi / 2 * radius
    a = np.asarray(a, float)
    th = np.clip((a - leg) / radius, 0, np.pi / 2)
    on_leg, on_arc = a <= leg, (a > leg) & (a <= leg + arc)
    x = np.where(on_leg, 0.0, np.where(on_arc, radius * (np.cos(th) - 1), -radius - (a - leg - arc)))
    y = np.where(on_leg, -(leg + radius) + a, np.where(on_arc, radius * np.sin(th) - radius, 0.0))
    tx = np.where(on_leg, 0.0, np.where(on_arc, -np.sin(th), -1.0))
    ty = np.where(on_leg, 1.0, np.where(on_arc, np.cos(th), 0.0))
    return np.stack([x, y], -1), np.stack([tx, ty], -1)


def cove_corner(s, t, leg=0.12, radius=0.12, height=0.2, cove=0.025):
    """The inside of an L-shaped wall with a rounded corner (radius above the standoff), its
    profile a concave cove: the wall recedes from the working side up to `cove` at mid-height."""
    length = 2 * leg + np.pi / 2 * radius
    xy, tangent = _l_curve(t * length, leg, radius)
    inward = np.stack([-tangent[..., 1], tangent[..., 0]], -1)  # toward the inside of the L
    recede = -cove * np.sin(np.pi * s)
    p = xy + recede[..., None] * inward
    return np.concatenate([p, (s * height)[..., None]], -1)


def bent_channel(s, t, length=0.36, bend_radius=0.45, height=0.2, depth=0.03):
    """A shallow channel (concave across its height) bent round a vertical axis on +x; U starts at
    the origin going +y and the working side is the outside of the bend (-x at the start)."""
    th = t * length / bend_radius
    outward = np.stack([-np.cos(th), np.sin(th)], -1)  # from the bend's centre (bend_radius, 0)
    xy = np.array([bend_radius, 0.0]) + bend_radius * outward
    recede = -depth * np.sin(np.pi * s)  # toward the centre: concave seen from outside
    p = xy + recede[..., None] * outward
    return np.concatenate([p, (s * height)[..., None]], -1)


@dataclass(frozen=True)
class Family:
    surface_type: str
    patch: Callable
    frame: np.ndarray  # S_f in the mesh frame
    facing_hint: Tuple[float, float, float]  # which side is the working side (mesh frame)


FAMILIES: Dict[str, Family] = {
    # SoT: C_0 at z = 0 along the bottom edge; v = 0 at the end nearer S_f's origin (y < 0).
    "wavy_panel": Family("SoT", wavy_panel, translation(0, -0.18, 0), (-1, 0, 0)),
    "bulged_panel": Family("SoT", bulged_panel, translation(0, -0.16, 0), (-1, 0, 0)),
    "concave_trough": Family("SoT", concave_trough, translation(0, -0.15, 0), (-1, 0, 0)),
    # SoR: the axis is z; C_0 on the phi = 0 edge.
    "half_bell": Family("SoR", half_bell, np.eye(4), (0, 1, 0)),
    "vase_segment": Family("SoR", vase_segment, np.eye(4), (np.cos(1.13), np.sin(1.13), 0)),
    "cone_segment": Family("SoR", cone_segment, np.eye(4), (np.cos(0.96), np.sin(0.96), 0)),
    # SoTR: p_0 at the start of U, U leaving it toward +y.
    "cove_corner": Family("SoTR", cove_corner, translation(0, -0.24, 0), (-1, -1, 0)),
    "bent_channel": Family("SoTR", bent_channel, np.eye(4), (-1, 0, 0)),
}


def _warp(x: np.ndarray, amount: float) -> np.ndarray:
    """A monotone map of [0, 1] onto itself whose slope runs from 1 - amount to 1 + amount."""
    return x + amount * np.sin(2 * np.pi * x) / (2 * np.pi)


def _parameters(tri: Triangulation, rng: np.random.Generator) -> np.ndarray:
    """(rows + 1, cols + 1, 2) parameters (s, t); boundary vertices move only along the boundary."""
    s = np.linspace(0, 1, tri.rows + 1)
    t = np.linspace(0, 1, tri.cols + 1)
    ss, tt = np.meshgrid(s, t, indexing="ij")
    if tri.jitter:
        ds, dt = 1 / tri.rows, 1 / tri.cols
        js = rng.uniform(-tri.jitter, tri.jitter, ss.shape) * ds
        jt = rng.uniform(-tri.jitter, tri.jitter, tt.shape) * dt
        js[[0, -1], :] = 0
        jt[:, [0, -1]] = 0
        ss, tt = ss + js, tt + jt
    if tri.warp:
        ss, tt = _warp(ss, tri.warp * 0.7), _warp(tt, tri.warp)
    return np.stack([ss, tt], -1)


def _faces(tri: Triangulation, rng: np.random.Generator) -> np.ndarray:
    r, c = np.meshgrid(np.arange(tri.rows), np.arange(tri.cols), indexing="ij")
    a = (r * (tri.cols + 1) + c).ravel()
    b, d = a + 1, a + tri.cols + 1
    e = d + 1
    flip = rng.random(a.shape) < tri.flip
    first = np.where(flip[:, None], np.stack([a, b, d], 1), np.stack([a, b, e], 1))
    second = np.where(flip[:, None], np.stack([b, e, d], 1), np.stack([a, e, d], 1))
    return np.concatenate([first, second]).astype(np.int64)


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals, along the face winding."""
    tri = vertices[faces]
    fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    vn = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(vn, faces[:, k], fn)
    return vn / np.linalg.norm(vn, axis=1, keepdims=True)


def make_shape(name: str, tri: Triangulation = REGULAR, noise: float = 0.0, seed: int = 0) -> Shape:
    """The shape `name` of FAMILIES, triangulated by `tri`, with Gaussian noise of sigma `noise` (m)
    along the vertex normals; deterministic from `seed`."""
    family = FAMILIES[name]
    rng = np.random.default_rng(seed)
    st = _parameters(tri, rng)
    vertices = family.patch(st[..., 0], st[..., 1]).reshape(-1, 3)
    faces = _faces(tri, rng)
    tri_pts = vertices[faces]
    area_normal = np.cross(tri_pts[:, 1] - tri_pts[:, 0], tri_pts[:, 2] - tri_pts[:, 0]).sum(0)
    if area_normal @ np.asarray(family.facing_hint, float) < 0:
        faces = faces[:, ::-1].copy()
        area_normal = -area_normal
    if noise:
        vertices = vertices + rng.normal(0.0, noise, len(vertices))[:, None] * vertex_normals(vertices, faces)
    facing = area_normal / np.linalg.norm(area_normal)
    up = family.frame[:3, 2].copy()
    return Shape(name, family.surface_type, vertices, faces, family.frame.copy(), facing, up)


def write_ply(path, vertices: np.ndarray, faces: np.ndarray) -> None:
    """ASCII PLY, 9 significant digits (so noise of 0.3 mm survives in mm or m)."""
    lines = ["ply", "format ascii 1.0", "comment freecover test corpus",
             f"element vertex {len(vertices)}", "property double x", "property double y", "property double z",
             f"element face {len(faces)}", "property list uchar int vertex_indices", "end_header"]
    lines += [f"{x:.9g} {y:.9g} {z:.9g}" for x, y, z in vertices]
    lines += [f"3 {a} {b} {c}" for a, b, c in faces]
    with open(path, "w", encoding="ascii") as f:
        f.write("\n".join(lines) + "\n")


def write_stl(path, vertices: np.ndarray, faces: np.ndarray) -> None:
    """ASCII STL (double precision text)."""
    tri = vertices[faces]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    lines = ["solid corpus"]
    for n, t in zip(normals, tri):
        lines += [f"facet normal {n[0]:.9g} {n[1]:.9g} {n[2]:.9g}", "outer loop"]
        lines += [f"vertex {p[0]:.9g} {p[1]:.9g} {p[2]:.9g}" for p in t]
        lines += ["endloop", "endfacet"]
    lines.append("endsolid corpus")
    with open(path, "w", encoding="ascii") as f:
        f.write("\n".join(lines) + "\n")
