"""The surface area through Python: curve C_0, the uv map and the uv grid on analytic meshes."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

import freecover_cpp as fc


def cylinder(radius=0.2, height=0.4, phi_max=math.pi, ns=48, nt=20):
    """A partial cylinder about z as a plain object with .vertices and .faces (int32)."""
    phi = np.linspace(0.0, phi_max, ns + 1)
    z = np.linspace(0.0, height, nt + 1)
    p, h = np.meshgrid(phi, z, indexing="ij")
    vertices = np.column_stack([radius * np.cos(p).ravel(), radius * np.sin(p).ravel(), h.ravel()])
    faces = []
    for i in range(ns):
        for k in range(nt):
            a, b, c, d = i * (nt + 1) + k, (i + 1) * (nt + 1) + k, (i + 1) * (nt + 1) + k + 1, i * (nt + 1) + k + 1
            faces += [(a, b, c), (a, c, d)]
    return SimpleNamespace(vertices=vertices, faces=np.asarray(faces, dtype=np.int32))


def rot_z(angle):
    t = np.eye(4)
    t[:2, :2] = [[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]]
    return t


def test_curve_c0_follows_the_frame():
    mesh = cylinder()
    c0 = fc.curve_c0(mesh, "SoR", np.eye(4))
    assert c0.shape[1] == 3 and len(c0) > 2
    assert np.allclose(c0[:, 1], 0.0) and np.allclose(c0[:, 0], 0.2)
    assert c0[0, 2] == pytest.approx(0.0)  # v = 0 at the end nearer the S_f origin
    turned = fc.curve_c0(mesh, fc.SurfaceType.SoR, rot_z(math.pi / 2))
    assert np.allclose(turned[:, 0], 0.0, atol=1e-9) and np.allclose(turned[:, 1], 0.2)
    assert np.sum(np.linalg.norm(np.diff(turned, axis=0), axis=1)) == pytest.approx(0.4)


def test_uv_map_of_a_cylinder_is_r_phi_and_z():
    mesh = cylinder()
    uv_map = fc.build_uv_map(mesh, "SoR")
    phi = np.arctan2(mesh.vertices[:, 1], mesh.vertices[:, 0]) % (2 * math.pi)
    assert np.allclose(uv_map.vertex_uv[:, 0], 0.2 * phi, atol=1e-9)
    assert np.allclose(uv_map.vertex_uv[:, 1], mesh.vertices[:, 2], atol=1e-9)
    assert uv_map.c0_length == pytest.approx(0.4)
    assert uv_map.warnings == []
    assert uv_map.frame.shape == (4, 4)
    assert "SoR" in repr(uv_map)


def test_grid_on_a_cylinder_has_the_expected_cells():
    mesh = cylinder()
    grid = fc.build_uv_grid(mesh, "SoR", frame=None, cell=(0.02, 0.02))
    # u spans the half circle 0.2 pi = 0.628 m: 31 whole cells and a centre at 0.63 m just outside;
    # v spans 0.4 m: 20 cells.
    assert grid.size == 31 * 20 == len(grid)
    assert grid.jk.shape == (grid.size, 2) and grid.points.shape == (grid.size, 3)
    assert np.allclose(np.linalg.norm(grid.points[:, :2], axis=1), 0.2, atol=1e-3)
    radial = grid.points[:, :2] / np.linalg.norm(grid.points[:, :2], axis=1, keepdims=True)
    outward = np.einsum("ij,ij->i", grid.normals[:, :2], radial)
    flipped = fc.build_uv_grid(mesh, "SoR", cell=(0.02, 0.02), normal_sign=-1)
    assert np.allclose(np.einsum("ij,ij->i", flipped.normals[:, :2], radial), -outward)
    i = grid.index(3, 4)
    assert grid.cell_at(grid.uv[i]) == i
    assert sorted(grid.neighbours(i)) == sorted(grid.index(j, k) for j, k in [(2, 4), (4, 4), (3, 3), (3, 5)])
    assert len(grid.neighbours(i, eight=True)) == 8
    point = grid.surface_at(grid.uv[i])
    assert np.allclose(point.point, grid.points[i]) and point.face == grid.faces[i]
    assert np.allclose(grid.uv_of(point.face, point.barycentric), grid.uv[i])
    assert grid.surface_at((-1.0, -1.0)) is None
    (outer,) = grid.boundary
    assert outer.shape[1] == 2
    area = 0.5 * np.sum(outer[:, 0] * np.roll(outer[:, 1], -1) - np.roll(outer[:, 0], -1) * outer[:, 1])
    assert area == pytest.approx(0.2 * math.pi * 0.4, rel=1e-6)  # counter-clockwise
    assert grid.uv_map.type == fc.SurfaceType.SoR
    assert "cells=620" in repr(grid)


def test_a_misplaced_frame_is_reported():
    mesh = cylinder(phi_max=2 * math.pi - 1e-9, ns=64)
    off_axis = np.eye(4)
    off_axis[:3, 3] = [0.15, 0.05, 0.0]
    with pytest.raises(fc.InvalidInputError, match="does not fit"):
        fc.build_uv_map(mesh, "SoR", off_axis)
    above = np.eye(4)
    above[2, 3] = 1.0
    assert len(fc.curve_c0(mesh, "SoT", above)) == 0
    with pytest.raises(fc.InvalidInputError, match="misses the mesh"):
        fc.build_uv_map(mesh, "SoT", above)


def test_bad_arguments_raise_clear_errors():
    mesh = cylinder()
    with pytest.raises(fc.InvalidInputError, match="unknown surface type"):
        fc.build_uv_map(mesh, "cone")
    with pytest.raises(fc.InvalidInputError, match="4x4"):
        fc.build_uv_map(mesh, "SoR", np.eye(3))
    with pytest.raises(fc.InvalidInputError, match="du"):
        fc.build_uv_grid(mesh, "SoR", cell=(0.0, 0.01))
    with pytest.raises(fc.InvalidInputError, match="vertices"):
        fc.build_uv_map(object(), "SoR")
