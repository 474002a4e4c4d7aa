"""Scan defects in load_mesh: each written into a generated mesh, each named with where it is."""

import numpy as np
import pytest
import trimesh

import freecover_cpp as fc
from scan_surfaces import sine_wall


def _load(tmp_path, vertices, faces, name="part.ply"):
    path = tmp_path / name
    trimesh.Trimesh(vertices, faces, process=False).export(path)
    with pytest.warns(fc.MeshWarning) as record:
        mesh = fc.load_mesh(path)
    return mesh, [str(r.message) for r in record]


def test_a_clean_wall_raises_nothing(tmp_path):
    v, f, _, _ = sine_wall(40, 25)
    path = tmp_path / "wall.ply"
    trimesh.Trimesh(v, f, process=False).export(path)
    assert fc.load_mesh(path).warnings == []


def test_a_hole_is_named_with_its_position_and_size(tmp_path):
    v, f, _, _ = sine_wall(40, 25)
    centre = v[f].mean(axis=1)
    near = np.linalg.norm(centre - [0.4, 0.0, 0.25], axis=1) < 0.04  # faces of 2 x 2 cm: a hole of 5-8 cm
    mesh, messages = _load(tmp_path, v, f[~near])
    (hole,) = [m for m in messages if "hole" in m]
    assert "1 hole(s)" in hole
    size = float(hole.split("hole(s) in the surface (the uv grid stops at their edges): ")[1].split(" mm")[0])
    assert 40 < size < 90
    at = np.array(hole.split(" at [")[1].split("]")[0].split(), dtype=float)
    np.testing.assert_allclose(at[[0, 2]], [0.4, 0.25], atol=0.01)


def test_small_islands_are_dropped_and_counted(tmp_path):
    v, f, _, _ = sine_wall(40, 25)
    bit = np.array([[1.0, 1.0, 1.0], [1.002, 1.0, 1.0], [1.0, 1.002, 1.0]])
    vertices = np.vstack([v, bit, bit + 0.1])
    faces = np.vstack([f, [[len(v), len(v) + 1, len(v) + 2]], [[len(v) + 3, len(v) + 4, len(v) + 5]]])
    mesh, messages = _load(tmp_path, vertices, faces)
    assert len(mesh.faces) == len(f) and len(mesh.vertices) == len(v)
    (dropped,) = [m for m in messages if "island" in m]
    assert "dropped 2 small island(s) of 2 faces" in dropped and "mm^2" in dropped
    assert not any("components" in m for m in messages)


def test_two_large_components_are_both_kept_with_a_warning(tmp_path):
    v, f, _, _ = sine_wall(40, 25)
    mesh, messages = _load(tmp_path, np.vstack([v, v + [0, 0.5, 0]]), np.vstack([f, f + len(v)]))
    assert len(mesh.faces) == 2 * len(f)
    assert any("2 separate connected components" in m for m in messages)


def test_duplicate_and_sliver_faces_are_named(tmp_path):
    v, f, _, _ = sine_wall(40, 25)
    sliver_tip = 0.5 * (v[f[7, 0]] + v[f[7, 1]]) + [0, 0, 1e-5]
    vertices = np.vstack([v, sliver_tip])
    faces = np.vstack([f, f[3], [[f[7, 0], f[7, 1], len(v)]]])
    _, messages = _load(tmp_path, vertices, faces)
    assert any("1 duplicate face(s) (e.g. face 3 repeated)" in m for m in messages)
    assert any("sliver face(s)" in m and f"face {len(f) + 1}" in m for m in messages)


def test_inconsistently_oriented_faces_are_named(tmp_path):
    v, f, _, _ = sine_wall(40, 25)
    flipped = f.copy()
    flipped[100] = flipped[100][::-1]
    _, messages = _load(tmp_path, v, flipped)
    (message,) = [m for m in messages if "oriented" in m]
    assert "first in face 100" in message
