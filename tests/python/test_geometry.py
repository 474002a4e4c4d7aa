"""The geometry bindings: validate_mesh, MeshIndex and SurfacePoint, with input checks."""

import math

import numpy as np
import pytest

import freecover_cpp as fc


@pytest.fixture(scope="module")
def cube():
    """The cube [0, 1]^3, 12 faces wound outward."""
    vertices = np.array([[i & 1, (i >> 1) & 1, (i >> 2) & 1] for i in range(8)], dtype=np.float64)
    faces = np.array(
        [[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4],
         [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]],
        dtype=np.int32,
    )
    return vertices, faces


def test_index_properties_and_repr(cube):
    index = fc.MeshIndex(*cube)
    assert index.num_faces == 12
    assert index.area == pytest.approx(6.0)
    assert repr(index) == "MeshIndex(vertices=8, faces=12, area=6 m^2)"
    np.testing.assert_array_equal(index.faces, cube[1])
    np.testing.assert_array_equal(index.vertices, cube[0])
    np.testing.assert_allclose(index.face_normal(0), [0, 0, -1])


def test_first_hit(cube):
    index = fc.MeshIndex(*cube)
    hit = index.first_hit(np.array([0.3, 0.6, -2.0]), [0.0, 0.0, 4.0])
    assert isinstance(hit, fc.SurfacePoint)
    assert hit.face in (0, 1)
    assert hit.distance == pytest.approx(2.0)
    np.testing.assert_allclose(hit.point, [0.3, 0.6, 0.0], atol=1e-15)
    corners = cube[0][cube[1][hit.face]]
    np.testing.assert_allclose(hit.barycentric @ corners, hit.point, atol=1e-15)
    assert repr(hit).startswith(f"SurfacePoint(face={hit.face}, barycentric=[")
    assert index.first_hit([2, 2, -1], [0, 0, 1]) is None
    assert index.first_hit([0.5, 0.5, -1], [0, 0, 1], max_distance=0.5) is None
    assert index.first_hit([0.5, 0.5, -1], [0, 0, 1], max_distance=1.0).distance == pytest.approx(1.0)


def test_closest_point_and_barycentric(cube):
    index = fc.MeshIndex(*cube)
    nearest = index.closest_point([2.0, 2.0, 2.0])
    np.testing.assert_allclose(nearest.point, [1, 1, 1], atol=1e-15)
    assert nearest.distance == pytest.approx(math.sqrt(3))
    weights = index.barycentric(2, [0.25, 0.5, 7.0])  # face 2 is (0,0,1) (1,0,1) (0,1,1)
    np.testing.assert_allclose(weights, [0.25, 0.25, 0.5], atol=1e-15)


def test_validate_mesh_errors_name_the_fault(cube):
    vertices, faces = cube
    fc.validate_mesh(vertices, faces)
    bad = vertices.copy()
    bad[5, 0] = np.nan
    with pytest.raises(fc.MeshError, match="^vertex 5 has a non-finite coordinate$"):
        fc.validate_mesh(bad, faces)
    with pytest.raises(fc.MeshError, match="^face 3 references vertex 8 but the mesh has 8 vertices$"):
        fc.validate_mesh(vertices, np.where(np.arange(12)[:, None] == 3, 8, faces).astype(np.int32))
    with pytest.raises(fc.MeshError, match=r"^face 0 is degenerate \(area 0 m\^2\)$"):
        fc.MeshIndex(vertices, np.array([[0, 0, 1]], dtype=np.int32))


@pytest.mark.parametrize(
    "vertices, faces, message",
    [
        (np.zeros((3, 2)), np.zeros((1, 3), np.int32), r"vertices must have shape \(n, 3\), got \(3, 2\)"),
        (np.zeros(9), np.zeros((1, 3), np.int32), r"vertices must have shape \(n, 3\), got \(9,\)"),
        (np.zeros((3, 3), np.int32), np.zeros((1, 3), np.int32), "vertices must be a float array, got dtype int32"),
        (np.zeros((3, 3)), np.zeros((1, 3)), "faces must be an int32 array, got dtype float64"),
        (np.zeros((3, 3)), np.zeros((1, 3), np.int64), r"faces must be an int32 array, got dtype int64 \(convert"),
        (np.zeros((3, 3)), np.zeros((1, 4), np.int32), r"faces must have shape \(n, 3\), got \(1, 4\)"),
    ],
)
def test_wrong_arrays_are_invalid_input(vertices, faces, message):
    with pytest.raises(fc.InvalidInputError, match=message):
        fc.validate_mesh(vertices, faces)
    with pytest.raises(fc.InvalidInputError, match=message):
        fc.MeshIndex(vertices, faces)


def test_non_contiguous_and_float32_arrays_are_accepted(cube):
    vertices, faces = cube
    wide = np.zeros((8, 6))
    wide[:, ::2] = vertices  # a strided view
    index = fc.MeshIndex(wide[:, ::2], np.asfortranarray(faces))
    assert index.area == pytest.approx(6.0)
    assert fc.MeshIndex(vertices.astype(np.float32), faces).area == pytest.approx(6.0)


def test_bad_queries_are_invalid_input(cube):
    index = fc.MeshIndex(*cube)
    with pytest.raises(fc.InvalidInputError, match="direction must have 3 entries, got 2"):
        index.first_hit([0, 0, 0], [0, 1])
    with pytest.raises(fc.InvalidInputError, match="ray direction is the zero vector"):
        index.first_hit([0, 0, 0], [0, 0, 0])
    with pytest.raises(fc.InvalidInputError, match="point has non-finite entries"):
        index.closest_point([0, np.inf, 0])
    with pytest.raises(fc.InvalidInputError, match="face 12 is out of range: the mesh has 12 faces"):
        index.face_normal(12)
