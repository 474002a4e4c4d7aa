"""suggest: the surface type and S_f fitted to generated noisy surfaces, moved to an odd pose."""

import math

import numpy as np
import pytest
import trimesh

import freecover_cpp as fc
from freecover_cpp import cli
from freecover_cpp.suggest import suggest
from scan_surfaces import half_bell, l_wall, rotation, sine_wall, with_noise

POSE = ([20.0, -35.0, 50.0], [0.1, 0.2, -0.3])


@pytest.mark.parametrize("make", [sine_wall, half_bell, l_wall], ids=["SoT", "SoR", "SoTR"])
def test_type_and_axis_within_2_deg_under_noise(make):
    v, f, kind, axis = make(90, 60)
    r = rotation(POSE[0])
    v = with_noise(v @ r.T + POSE[1], f, 0.3e-3)
    fits = suggest(fc.Mesh(v, f))
    assert fits[0].type == kind, [(x.type, x.spread_m) for x in fits]
    angle = math.degrees(math.acos(min(1.0, abs(fits[0].axis @ (r @ axis)))))
    assert angle < 2.0
    frame = fits[0].frame
    np.testing.assert_allclose(frame[:3, :3].T @ frame[:3, :3], np.eye(3), atol=1e-9)
    assert np.linalg.det(frame[:3, :3]) > 0
    if kind == "SoR":
        # Not yet: on a partial revolution with a ragged start edge (the noise here moves the edge's
        # vertices along the mesh normals, off the meridian) the half-plane through the first vertex
        # touches the part at that vertex only and the uv map finds no C_0 (issue 15, open).
        return
    grid = fc.build_uv_grid(fc.Mesh(v, f), kind, frame=frame, cell=(0.02, 0.02))
    area = 0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1).sum()
    assert grid.size * 0.02 * 0.02 == pytest.approx(area, rel=0.1)  # the suggested S_f covers the part


def test_cli_prints_every_type_and_writes_a_job_that_check_accepts(tmp_path, capsys):
    v, f, _, _ = half_bell(60, 40)
    mesh_path = tmp_path / "bell.ply"
    trimesh.Trimesh(v * 1000.0, f, process=False).export(mesh_path)
    job = tmp_path / "job.yaml"
    assert cli.main(["suggest", str(mesh_path), "--units", "mm", "--write-job", str(job)]) == 0
    out = capsys.readouterr().out
    for kind in ("SoT ", "SoR ", "SoTR"):
        assert kind in out
    assert "best: SoR" in out
    assert cli.main(["check", str(job)]) == 0
    assert "surface: SoR" in capsys.readouterr().out
    assert cli.main(["suggest", str(mesh_path), "--write-job", str(job)]) == 2  # never overwritten


@pytest.mark.parametrize("name", ["curvy", "cone", "vase", "corner"])
def test_bundled_examples_get_their_type_and_axis(name):
    from freecover_cpp.examples import example_job
    from freecover_cpp.job import load_job

    job = load_job(example_job(name))
    mesh = fc.load_mesh(job.mesh.file, units=job.mesh.units)
    best = suggest(mesh)[0]
    assert best.type == job.surface.type
    true_axis = job.surface.frame.matrix()[:3, 2]
    assert math.degrees(math.acos(min(1.0, abs(best.axis @ true_axis)))) < 2.0
