"""Feasibility (Algorithms 1-2) from Python: a plate inside and outside the Panda's reach."""

import math

import numpy as np
import pytest

import freecover_cpp as fc

READY = np.array([0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4])


def plate(x0, n=4, length=0.2, width=0.2, z=0.25):
    """A horizontal plate of n x n quads, normal +z, x in [x0, x0 + length], centred on y = 0."""
    xs = np.linspace(x0, x0 + length, n + 1)
    ys = np.linspace(-width / 2, width / 2, n + 1)
    vertices = np.array([[x, y, z] for y in ys for x in xs])
    faces = []
    for j in range(n):
        for i in range(n):
            a, b, c, d = j * (n + 1) + i, j * (n + 1) + i + 1, (j + 1) * (n + 1) + i + 1, (j + 1) * (n + 1) + i
            faces += [[a, b, c], [a, c, d]]
    return vertices, np.array(faces, dtype=np.int32)


def check(x0, **options):
    vertices, faces = plate(x0)
    index = fc.MeshIndex(vertices, faces)
    frame = np.eye(4)  # S_f: x along the plate normal, z along the plate's x (the sweep), origin mid-plate
    frame[:3, 0] = [0, 0, 1]
    frame[:3, 1] = [0, -1, 0]
    frame[:3, 2] = [1, 0, 0]
    frame[:3, 3] = [x0 + 0.1, 0, 0.25]
    grid = fc.build_uv_grid(index, "SoT", frame=frame, cell=(0.04, 0.04))
    tool = np.eye(4)
    tool[2, 3] = 0.1
    task = fc.TaskConstraints(offset=0.1, max_angle=math.radians(10))
    robot = fc.RobotModel.builtin("panda")
    return grid, fc.check_feasibility(robot, tool, index, grid, 1, task, fc.FeasibilityOptions(**options), READY,
                                      keep_chains=True)


def test_plate_inside_the_workspace_is_one_component():
    grid, r = check(0.35, variant="pseudo_inverse")
    assert r.feasible, r.reason
    assert r.num_components == 1
    cells = r.component.shape[0]
    assert (r.component == 0).all()
    assert r.cell_q.shape == (cells, 7) and np.isfinite(r.cell_q).all()
    assert r.edges.shape[1] == 2 and r.edges.shape[0] > 0
    assert set(r.status) <= {"connected", "start"}
    assert r.counters["pairs_checked"] >= r.edges.shape[0]
    step = fc.FeasibilityOptions().step
    for chain in r.edge_chains:  # consecutive configurations one lattice step apart
        steps = np.abs(np.diff(chain, axis=0)) / step
        assert np.allclose(steps, np.round(steps)) and np.allclose(steps.max(axis=1), 1.0)


def test_plate_out_of_reach_names_the_start_cell():
    _, r = check(1.85)
    assert not r.feasible
    assert "no IK at the start cell" in r.reason
    assert set(r.status) == {"no_ik"}
    assert np.isnan(r.cell_q).all()
    assert r.regions and r.regions[0]["status"] == "no_ik"


def test_options_reject_an_unknown_variant():
    with pytest.raises(fc.InvalidInputError, match="variant"):
        fc.FeasibilityOptions(variant="fastest")
    assert "pseudo_inverse" in repr(fc.FeasibilityOptions(variant="pseudo_inverse"))
