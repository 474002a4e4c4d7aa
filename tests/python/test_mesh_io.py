"""load_mesh: every format round trip, units, each bad input named, each warning raised."""

import pathlib

import numpy as np
import pytest
import trimesh

import freecover_cpp as fc

FORMATS = ["stl", "obj", "ply", "off", "glb"]


@pytest.fixture(scope="module")
def sphere():
    """A 0.2 m icosphere: a plausible part in metres, one component, manifold."""
    return trimesh.creation.icosphere(subdivisions=2, radius=0.1)


def write(tmp_path: pathlib.Path, name: str, text: str) -> pathlib.Path:
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("extension", FORMATS)
def test_each_format_round_trips(tmp_path, sphere, extension):
    path = tmp_path / f"part.{extension}"
    sphere.export(path)
    mesh = fc.load_mesh(path)
    assert mesh.vertices.dtype == np.float64 and mesh.vertices.flags.c_contiguous
    assert mesh.faces.dtype == np.int32 and mesh.faces.flags.c_contiguous
    assert mesh.vertices.shape == sphere.vertices.shape
    assert mesh.faces.shape == sphere.faces.shape
    assert mesh.source == path and mesh.units == "m" and mesh.warnings == []
    # STL, PLY and GLB store float32, trimesh writes OBJ with 8 decimals: about 1e-8 m on this part.
    tolerance = 1e-12 if extension == "off" else 1e-8
    if extension == "stl":  # STL has no vertex indices: compare the triangles, which keep their order
        np.testing.assert_allclose(mesh.vertices[mesh.faces], sphere.vertices[sphere.faces], atol=tolerance)
    else:
        np.testing.assert_allclose(mesh.vertices, sphere.vertices, atol=tolerance)
        np.testing.assert_array_equal(mesh.faces, sphere.faces)


def test_glb_scene_applies_node_transforms(tmp_path):
    box = trimesh.creation.box(extents=(0.1, 0.1, 0.1))
    shift = trimesh.transformations.translation_matrix([0.5, 0.0, 0.0])
    turn = trimesh.transformations.rotation_matrix(np.pi / 2, [0, 0, 1])
    scene = trimesh.Scene()
    scene.add_geometry(box, node_name="a", geom_name="box", transform=shift)
    scene.add_geometry(box, node_name="b", geom_name="box", transform=turn @ shift)
    path = tmp_path / "two_boxes.glb"
    scene.export(path)
    with pytest.warns(fc.MeshWarning, match="2 separate connected components"):
        mesh = fc.load_mesh(path)
    assert len(mesh.faces) == 2 * len(box.faces)
    centres = [mesh.vertices[: len(box.vertices)].mean(axis=0), mesh.vertices[len(box.vertices) :].mean(axis=0)]
    np.testing.assert_allclose(sorted(map(tuple, np.round(centres, 6))), [(0.0, 0.5, 0.0), (0.5, 0.0, 0.0)], atol=1e-6)


@pytest.mark.parametrize("units, scale", [("m", 1.0), ("cm", 0.01), ("mm", 0.001), ("in", 0.0254)])
def test_units_scale_to_metres(tmp_path, units, scale):
    part = trimesh.creation.icosphere(subdivisions=1, radius=0.1 / scale)  # 0.1 m in the declared units
    path = tmp_path / "part.ply"
    part.export(path)
    mesh = fc.load_mesh(path, units=units)
    as_stored = trimesh.load_mesh(path, process=False).vertices  # float32 in PLY
    np.testing.assert_allclose(mesh.vertices, as_stored * scale, rtol=1e-15)
    assert mesh.units == units
    np.testing.assert_allclose(np.linalg.norm(mesh.vertices, axis=1), 0.1, rtol=1e-6)


def test_unknown_units_are_invalid_input(tmp_path, sphere):
    path = tmp_path / "part.ply"
    sphere.export(path)
    with pytest.raises(fc.InvalidInputError, match="units must be one of m, cm, mm, in; got 'ft'"):
        fc.load_mesh(path, units="ft")


OBJ_TRIANGLE = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n"


@pytest.mark.parametrize(
    "name, content, message",
    [
        ("garbage.ply", b"\x00\xffnot a mesh\x13\x37" * 20, r"cannot be read as \.ply"),
        ("garbage.glb", b"\x00\xffnot a mesh\x13\x37" * 20, r"cannot be read as \.glb"),
        ("garbage.stl", b"\x00\xffnot a mesh\x13\x37" * 3, r"mesh is empty \(no triangles"),
        ("empty.obj", b"", r"mesh is empty"),
        ("points.obj", OBJ_TRIANGLE.encode(), r"mesh is empty"),
        ("nan.obj", (OBJ_TRIANGLE + "v nan 0 1\nf 1 2 3\nf 1 2 5\n").encode(), r"vertex 4 has a non-finite coordinate"),
        (
            "nan.ply",
            b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
            b"element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n",
            r"vertex 1 has a non-finite coordinate",
        ),
        (
            "range.obj",
            (OBJ_TRIANGLE + "f 1 2 3\nf 2 4 3\nf 1 2 9\n").encode(),
            r"face 2 \(line 7\) references vertex 9 but the file has 4 vertices",
        ),
        (
            "range.off",
            b"OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n3 1 3 7\n",
            r"face 1 \(line 8\) references vertex 7 but the file has 4 vertices",
        ),
        (
            "flat.obj",
            (OBJ_TRIANGLE + "v 2 0 0\nf 1 2 3\nf 2 4 3\nf 1 2 5\n").encode(),
            r"face 2 is degenerate \(area 0 m\^2\)",
        ),
    ],
)
def test_bad_files_raise_mesh_error_naming_file(tmp_path, name, content, message):
    path = tmp_path / name
    path.write_bytes(content)
    with pytest.raises(fc.MeshError, match=message) as raised:
        fc.load_mesh(path)
    assert str(raised.value).startswith(str(path))


def test_missing_file(tmp_path):
    path = tmp_path / "nowhere.stl"
    with pytest.raises(fc.MeshError, match=f"^{path}: no such file$"):
        fc.load_mesh(path)


def test_unsupported_extension_lists_supported(tmp_path):
    path = write(tmp_path, "cloud.xyz", "0 0 0\n")
    with pytest.raises(fc.MeshError, match=r"cloud\.xyz: unsupported format '\.xyz' \(supported: \.stl, \.obj, \.ply, \.off, \.glb\)"):
        fc.load_mesh(path)


def test_degenerate_stl_face_is_named(tmp_path):
    part = trimesh.Trimesh(
        vertices=[[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0.1, 0.1, 0]], faces=[[0, 1, 2], [1, 3, 2], [1, 1, 3]], process=False
    )
    path = tmp_path / "flat.stl"
    part.export(path)
    with pytest.raises(fc.MeshError, match=r"flat\.stl: face 2 is degenerate"):
        fc.load_mesh(path)


def test_non_manifold_edge_warns(tmp_path):
    # Three triangles hinged on the edge (0, 0, 0)-(0.1, 0, 0).
    obj = "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nv 0 -0.1 0\nf 1 2 3\nf 1 2 4\nf 1 2 5\n"
    with pytest.warns(fc.MeshWarning, match=r"1 non-manifold edge\(s\) shared by more than 2 faces") as record:
        mesh = fc.load_mesh(write(tmp_path, "fan.obj", obj))
    assert len(record) == 1
    assert mesh.warnings == [str(record[0].message).split(": ", 1)[1]]


def test_several_components_warn(tmp_path):
    obj = "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.2\nv 0.1 0 0.2\nv 0 0.1 0.2\nf 1 2 3\nf 4 5 6\n"
    with pytest.warns(fc.MeshWarning, match="2 separate connected components"):
        mesh = fc.load_mesh(write(tmp_path, "two.obj", obj))
    assert len(mesh.warnings) == 1


def test_an_unused_vertex_between_two_pieces_is_no_island(tmp_path):
    # Vertex 4 belongs to no face and is listed between the two pieces' vertices: it was a piece of zero
    # area, "dropped" without a face to drop (IndexError).
    obj = ("v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 9 9 9\nv 0 0 0.2\nv 0.1 0 0.2\nv 0 0.1 0.2\n"
           "f 1 2 3\nf 5 6 7\n")
    with pytest.warns(fc.MeshWarning, match="2 separate connected components"):
        mesh = fc.load_mesh(write(tmp_path, "unused.obj", obj))
    assert len(mesh.faces) == 2 and not any("island" in w for w in mesh.warnings)


def test_seams_do_not_count_as_components(tmp_path, sphere):
    # The same sphere with every face's corners duplicated (as a seam-split GLB would have it). Not
    # several components; but the uv map cannot cross unjoined faces, so the duplicates are named.
    soup = trimesh.Trimesh(sphere.vertices[sphere.faces].reshape(-1, 3), np.arange(3 * len(sphere.faces)).reshape(-1, 3), process=False)
    path = tmp_path / "soup.ply"
    soup.export(path)
    with pytest.warns(fc.MeshWarning, match="duplicate vertices"):
        mesh = fc.load_mesh(path)
    assert len(mesh.warnings) == 1 and "duplicate vertices" in mesh.warnings[0]
    assert len(mesh.vertices) == 3 * len(sphere.faces)  # the file's own indexing is kept


@pytest.mark.parametrize("units, radius", [("m", 100.0), ("mm", 0.2)])
def test_implausible_size_warns(tmp_path, units, radius):
    part = trimesh.creation.icosphere(subdivisions=1, radius=radius)
    path = tmp_path / "part.off"
    part.export(path)
    diagonal = np.linalg.norm(np.ptp(part.vertices, axis=0)) * {"m": 1.0, "mm": 0.001}[units]
    with pytest.warns(fc.MeshWarning, match=rf"bounding-box diagonal is {diagonal:.4g} m with units='{units}'"):
        fc.load_mesh(path, units=units)


def test_mesh_repr_and_transformed(tmp_path, sphere):
    path = tmp_path / "part.obj"
    sphere.export(path)
    mesh = fc.load_mesh(path)
    assert repr(mesh) == f"Mesh('part.obj', {len(sphere.vertices)} vertices, {len(sphere.faces)} faces, units='m')"
    t = trimesh.transformations.rotation_matrix(0.3, [1, 2, 3])
    t[:3, 3] = [0.5, -0.2, 0.1]
    moved = mesh.transformed(t)
    np.testing.assert_allclose(moved.vertices, trimesh.transform_points(mesh.vertices, t), atol=1e-15)
    np.testing.assert_array_equal(moved.faces, mesh.faces)
    assert moved.source == mesh.source and moved.units == "m"
    mirrored = mesh.transformed(np.diag([-1.0, 1.0, 1.0, 1.0]))
    np.testing.assert_array_equal(mirrored.faces, mesh.faces[:, ::-1])
    index = fc.MeshIndex(mirrored.vertices, mirrored.faces)
    centroid = mirrored.vertices[mirrored.faces[0]].mean(axis=0)
    assert np.dot(index.face_normal(0), centroid) > 0  # still outward
    with pytest.raises(fc.InvalidInputError, match="4x4"):
        mesh.transformed(np.eye(3))


def test_mesh_from_arrays_normalises_dtypes():
    mesh = fc.Mesh(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float32), np.array([[0, 1, 2]], dtype=np.int64))
    assert mesh.vertices.dtype == np.float64 and mesh.faces.dtype == np.int32
    assert repr(mesh) == "Mesh(3 vertices, 1 faces, units='m')"
    with pytest.raises(fc.InvalidInputError, match="faces must be integers"):
        fc.Mesh(mesh.vertices, mesh.faces.astype(float))
