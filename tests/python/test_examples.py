"""The bundled examples: the paper's face counts, deterministic generation, placement per INTERFACES.md."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

import freecover_cpp as fc
from freecover_cpp.examples import ARRANGEMENTS, DATA_DIR, EXAMPLES, example_job, get_example
from freecover_cpp.job import load_job

ROOT = Path(__file__).resolve().parents[2]
PAPER_FACES = {"curvy": 68, "cone": 32, "vase": 3743, "corner": 9200}
SHOULDER = np.array([0.0, 0.0, 0.333])  # Panda joint 2, the centre of its reach
REACH = 0.855  # m, flange from the shoulder


def test_registry_has_the_papers_four_surfaces():
    assert {e.name: e.faces for e in EXAMPLES} == PAPER_FACES
    assert {e.name: e.surface_type for e in EXAMPLES} == {"curvy": "SoT", "cone": "SoR", "vase": "SoR", "corner": "SoTR"}
    assert len({Path(e.mesh_file).suffix for e in EXAMPLES}) == 3  # STL, PLY and OBJ are all exercised
    assert len({e.units for e in EXAMPLES}) >= 3
    assert DATA_DIR.parent == Path(fc.__file__).resolve().parent  # package data, found after pip install


def test_lookup_by_name_and_arrangement():
    assert example_job("cone") == DATA_DIR / "cone" / "job.yaml"
    assert example_job("vase/arr3") == DATA_DIR / "vase" / "arr3.yaml"
    assert get_example("Corner").name == "corner"
    with pytest.raises(fc.InvalidInputError, match="unknown example 'teapot'; choose one of curvy, cone"):
        example_job("teapot")
    with pytest.raises(fc.InvalidInputError, match="no arrangement 4"):
        example_job("cone/arr4")
    with pytest.raises(fc.InvalidInputError, match="expected NAME or NAME/arrK"):
        example_job("cone/left")
    assert "vase: SoR, 3743 faces" in get_example("vase").description(1)


def test_generator_reproduces_the_shipped_files_byte_for_byte(tmp_path):
    spec = importlib.util.spec_from_file_location("make_examples", ROOT / "scripts" / "make_examples.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    module.make_examples(tmp_path)
    for example in EXAMPLES:
        names = [example.mesh_file, "job.yaml"] + [f"arr{a}.yaml" for a in ARRANGEMENTS]
        for name in names:
            shipped, fresh = example.directory / name, tmp_path / example.name / name
            assert shipped.read_bytes() == fresh.read_bytes(), f"{shipped} is stale: run scripts/make_examples.py"


def _world_vertices(job, mesh) -> np.ndarray:
    pose = job.mesh.pose.matrix()
    return np.asarray(mesh.vertices) @ pose[:3, :3].T + pose[:3, 3]


@pytest.mark.parametrize("example", EXAMPLES, ids=lambda e: e.name)
def test_meshes_load_with_the_papers_face_counts_and_size(example):
    mesh = fc.load_mesh(example.directory / example.mesh_file, units=example.units)
    assert len(mesh.faces) == example.faces
    extent = np.ptp(np.asarray(mesh.vertices), axis=0)
    assert 0.25 <= extent.max() <= 0.5, extent  # metres: the units are declared right


@pytest.mark.parametrize("example", EXAMPLES, ids=lambda e: e.name)
@pytest.mark.parametrize("arrangement", sorted(ARRANGEMENTS))
def test_parts_face_up_toward_the_tool_within_reach(example, arrangement):
    """The parts lie in front of the robot with the working side up, where a Panda works best (tool
    pointing down or tilted down, as in its ready pose), not as walls facing it at shoulder height."""
    job = load_job(example.job(arrangement))
    mesh = fc.load_mesh(job.mesh.file, units=job.mesh.units)
    world = _world_vertices(job, mesh)
    tri = world[np.asarray(mesh.faces)]
    area_normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])  # length = 2 x area
    area = np.linalg.norm(area_normals, axis=1)
    normals = area_normals / area[:, None]
    # every face's working side (the winding normals, which the jobs select) looks up: the tool comes
    # from above ("auto" would judge the side from the base below the parts and may pick the underside)
    assert job.surface.tool_side == "normals"
    assert normals[:, 2].min() > 0.0, f"{(normals[:, 2] <= 0).sum()} faces look down or sideways"
    mean_normal = area_normals.sum(axis=0) / np.linalg.norm(area_normals.sum(axis=0))
    assert math.degrees(math.asin(mean_normal[2])) >= 35  # on the whole more up than sideways
    to_base = (SHOULDER - world.mean(axis=0))[:2]
    # tilted toward the robot, or at most a little away from it (the tool then leans back toward the base)
    assert mean_normal[:2] @ to_base / np.linalg.norm(to_base) > -0.35
    # the flange works offset + tool length (0.2 m) above the surface, within the arm's reach
    flange = tri.mean(axis=1) + 0.2 * normals
    assert np.linalg.norm(flange - SHOULDER, axis=1).max() < REACH
    assert world[:, 2].min() > 0.0  # above the table the robot stands on
    if arrangement == 1:  # comfortably in front of the base, at working height
        centre = (world.min(axis=0) + world.max(axis=0)) / 2
        assert 0.35 <= centre[0] <= 0.65 and abs(centre[1]) < 0.25, centre
        assert 0.03 <= world[:, 2].min() and world[:, 2].max() <= 0.40


@pytest.mark.parametrize("example", EXAMPLES, ids=lambda e: e.name)
def test_surface_frame_puts_c0_on_an_edge_of_the_part(example):
    """S_f as INTERFACES.md places it: SoT/SoTR origin on the part, the part above its xy-plane;
    SoR axis along z with the part at 0 <= phi, starting at phi = 0."""
    job = load_job(example.job(1))
    mesh = fc.load_mesh(job.mesh.file, units=job.mesh.units)
    frame = job.surface.frame.matrix(scale=job.mesh.scale)
    local = (np.asarray(mesh.vertices) - frame[:3, 3]) @ frame[:3, :3]  # vertices in S_f
    assert local[:, 2].min() == pytest.approx(0.0, abs=1e-6)  # the part starts on the xy-plane of S_f
    if example.surface_type == "SoR":
        phi = np.arctan2(local[:, 1], local[:, 0])
        phi = np.where(phi < -1e-6, phi + 2 * math.pi, phi)  # phi = pi may come out as -pi (float32 STL)
        assert phi.min() == pytest.approx(0.0, abs=1e-6) and phi.max() < math.pi
    else:
        assert np.linalg.norm(local, axis=1).min() == pytest.approx(0.0, abs=1e-6)  # origin on a vertex
        if example.surface_type == "SoTR":
            assert local[:, 1].min() == pytest.approx(0.0, abs=1e-6)  # U leaves p_0 toward +y
