"""SoR: where u is cut around the axis. A partial surface of revolution gets one contiguous phi range
(cut in its widest angular gap), whatever side of phi = 0 its edge falls on, clean or noisy; a surface
that closes around the axis stays periodic (the rows link across the seam)."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

import freecover_cpp as fc
from scan_surfaces import half_bell, with_noise

CELL = 0.02  # m


def turned(v, angle):
    """v turned about z by -angle (clockwise seen from +z)."""
    c, s = math.cos(angle), math.sin(angle)
    return v @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def grid_of(v, f):
    return fc.build_uv_grid(SimpleNamespace(vertices=v, faces=f), "SoR", cell=(CELL, CELL))


def closed_cylinder(radius=0.2, height=0.3, ns=90, nt=15):
    """A cylinder closed around z (the ring of vertices wraps: no seam in the mesh)."""
    phi = 2 * math.pi * np.arange(ns) / ns
    z = np.linspace(0.0, height, nt + 1)
    p, h = np.meshgrid(phi, z, indexing="ij")
    v = np.column_stack([radius * np.cos(p).ravel(), radius * np.sin(p).ravel(), h.ravel()])
    idx = np.arange(ns * (nt + 1)).reshape(ns, nt + 1)
    a, b = idx[:, :-1], np.roll(idx, -1, axis=0)[:, :-1]
    c, d = np.roll(idx, -1, axis=0)[:, 1:], idx[:, 1:]
    faces = np.vstack([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    return v, faces.astype(np.int32)


# Rotations of the half bell (phi in [0, pi]) about its axis: it then spans [-angle, pi - angle], its
# edge a noise's width (0.5 mm at r = 0.16 m) to more than a quarter turn behind C_0.
ANGLES = [0.0, 0.003, 0.3, math.pi / 2, 2.5]


@pytest.mark.parametrize("sigma", [0.0, 0.3e-3])
@pytest.mark.parametrize("angle", ANGLES)
def test_a_half_bell_straddling_phi_0_gets_one_contiguous_u_range(angle, sigma):
    v, f, _, _ = half_bell(ns=80, nt=60)
    if sigma:
        v = with_noise(v, f, sigma)
    grid = grid_of(turned(v, angle), f)
    reference = grid_of(half_bell(ns=80, nt=60)[0], f)
    # About the same cells as the unturned clean bell (a row's first cell may fall either side of an edge).
    assert abs(grid.size - reference.size) <= 0.05 * reference.size
    u = grid.uv[:, 0]
    assert u.max() - u.min() <= math.pi * 0.2 + 2 * CELL  # one half turn at the widest radius, not two pieces
    assert u.min() <= -angle * 0.16 + CELL and u.max() >= (math.pi - angle) * 0.16 - CELL
    jk = grid.jk
    for k in np.unique(jk[:, 1]):
        row = np.sort(jk[jk[:, 1] == k, 0])
        assert np.all(np.diff(row) == 1), f"row k = {k} has a gap: j = {row}"
    for i in range(grid.size):
        for n in grid.neighbours(i, eight=True):
            assert abs(jk[n, 0] - jk[i, 0]) <= 1, f"cell {tuple(jk[i])} neighbours {tuple(jk[n])} across the seam"


@pytest.mark.parametrize("sigma", [0.0, 0.3e-3])
@pytest.mark.parametrize("angle", [0.0, 0.01, 2.0])
def test_a_closed_cylinder_stays_periodic(angle, sigma):
    v, f = closed_cylinder()
    if sigma:
        v = with_noise(v, f, sigma)
    grid = grid_of(turned(v, angle), f)
    u = grid.uv[:, 0]
    assert u.min() >= -1e-9 and u.max() <= 2 * math.pi * 0.2 + CELL  # phi in [0, 2 pi) from C_0
    jk = grid.jk
    linked = 0
    for k in np.unique(jk[:, 1]):
        row = np.flatnonzero(jk[:, 1] == k)
        first, last = row[np.argmin(jk[row, 0])], row[np.argmax(jk[row, 0])]
        linked += first in grid.neighbours(last)
    assert linked == len(np.unique(jk[:, 1]))  # every row closes across the seam
