"""Generated scan-like surfaces for the tests: irregular triangulations of a SoT (a sine wall), a SoR
(a half bell) and a SoTR (an L-shaped wall with a rounded corner, leaning outward), each with its true
axis, optionally moved rigidly and given Gaussian noise along the vertex normals."""

from __future__ import annotations

import math

import numpy as np


def _grid(ns: int, nt: int, rng: np.random.Generator, jitter: float = 0.3):
    """(s, t) in [0, 1]^2 on an ns x nt grid, interior points jittered, and the triangles."""
    s, t = np.meshgrid(np.linspace(0, 1, ns + 1), np.linspace(0, 1, nt + 1), indexing="ij")
    inner = np.zeros_like(s, dtype=bool)
    inner[1:-1, 1:-1] = True
    s = s + inner * rng.uniform(-jitter, jitter, s.shape) / ns
    t = t + inner * rng.uniform(-jitter, jitter, t.shape) / nt
    idx = np.arange((ns + 1) * (nt + 1)).reshape(ns + 1, nt + 1)
    a, b, c, d = idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]
    even = ((np.arange(ns)[:, None] + np.arange(nt)[None, :]) % 2 == 0)
    f1 = np.where(even[..., None], np.stack([a, b, c], -1), np.stack([a, b, d], -1)).reshape(-1, 3)
    f2 = np.where(even[..., None], np.stack([a, c, d], -1), np.stack([b, c, d], -1)).reshape(-1, 3)
    return s.reshape(-1), t.reshape(-1), np.vstack([f1, f2]).astype(np.int32)


def sine_wall(ns=160, nt=100, seed=1):
    """SoT: y = 0.04 sin(2 pi x / 0.5), x in [0, 0.8], z in [0, 0.5]; axis +z."""
    s, t, f = _grid(ns, nt, np.random.default_rng(seed))
    x = 0.8 * s
    v = np.column_stack([x, 0.04 * np.sin(2 * math.pi * x / 0.5), 0.5 * t])
    return v, f, "SoT", np.array([0.0, 0.0, 1.0])


def half_bell(ns=160, nt=120, seed=2):
    """SoR: r = 0.16 + 0.04 sin(1.5 pi t), z = 0.45 t, phi in [0, pi]; axis +z through the origin."""
    s, t, f = _grid(ns, nt, np.random.default_rng(seed))
    r, phi = 0.16 + 0.04 * np.sin(1.5 * math.pi * t), math.pi * s
    v = np.column_stack([r * np.cos(phi), r * np.sin(phi), 0.45 * t])
    return v, f, "SoR", np.array([0.0, 0.0, 1.0])


def l_wall(ns=240, nt=90, seed=3):
    """SoTR: the foot U runs 0.4 m along +y, turns round a 0.15 m corner, runs 0.4 m along -x; the wall
    leans outward by 0.3 z^2 up to z = 0.4 m; U lies in a plane of normal +z."""
    s, t, f = _grid(ns, nt, np.random.default_rng(seed))
    leg, radius, height = 0.4, 0.15, 0.4
    corner = radius * math.pi / 2
    sigma = s * (2 * leg + corner)
    theta = np.clip((sigma - leg) / radius, 0.0, math.pi / 2)
    normal = np.column_stack([np.cos(theta), np.sin(theta)])
    centre = np.where(
        (sigma <= leg)[:, None], np.column_stack([np.zeros_like(sigma), sigma]),
        np.where((sigma <= leg + corner)[:, None], np.array([-radius, leg]) + radius * normal,
                 np.column_stack([-radius - (sigma - leg - corner), np.full_like(sigma, leg + radius)])))
    z = height * t
    g = centre + (0.3 * z * z)[:, None] * normal
    return np.column_stack([g, z]), f, "SoTR", np.array([0.0, 0.0, 1.0])


def vertex_normals(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    n = np.zeros_like(v)
    cross = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    for c in range(3):
        np.add.at(n, f[:, c], cross)
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def with_noise(v: np.ndarray, f: np.ndarray, sigma: float, seed: int = 7) -> np.ndarray:
    """Vertices moved along their normals by a Gaussian of standard deviation sigma (m)."""
    return v + np.random.default_rng(seed).normal(0.0, sigma, len(v))[:, None] * vertex_normals(v, f)


def rotation(rpy_deg) -> np.ndarray:
    r, p, y = np.radians(rpy_deg)
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx
