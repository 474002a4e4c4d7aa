"""The seeded-continuation oracle (tests/corpus/oracle.py) checked on its own: it connects a small reachable
panel, it reports the cells of a panel that leaves the arm's reach as unreached, and what it returns obeys
its stated rule when re-checked here with the other forward kinematics (independent.fk_single). Then the
planner against it on small corpus cases: never infeasible where the oracle connects every cell."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

import freecover_cpp as fc
from corpus import cases, independent, oracle

ALPHA = math.radians(10)
OFFSET = 0.10
TOOL = independent.default_tool()


def panel(x0: float, x1: float, y0: float, y1: float, z: float, cell: float = 0.03):
    """(cell_jk, points, normals) of a flat face-up panel z = const over [x0, x1] x [y0, y1], m."""
    xs, ys = np.arange(x0, x1 + 1e-9, cell), np.arange(y0, y1 + 1e-9, cell)
    jk = np.array([(j, k) for j in range(len(xs)) for k in range(len(ys))])
    points = np.array([(xs[j], ys[k], z) for j, k in jk])
    return jk, points, np.tile([0.0, 0.0, 1.0], (len(jk), 1))


def below_table(q: np.ndarray) -> bool:
    """A stand-in collision check: the elbow (joint 4's origin) may not come below z = 0.65 m (the free tree holds it at 0.63-0.66 m)."""
    return independent.fk_single(q, TOOL)[1][3, 2] < 0.65


@functools.lru_cache(maxsize=None)
def reachable(with_collisions: bool):
    jk, points, normals = panel(0.40, 0.55, -0.09, 0.09, 0.20)
    return jk, points, normals, oracle.continuation(jk, points, normals, OFFSET, ALPHA, TOOL,
                                                    collides=below_table if with_collisions else None)


def test_a_reachable_panel_is_connected_whole():
    jk, _, _, result = reachable(False)
    assert result.all_connected, f"{result.connected} of {result.cells} cells ({result.start_label})"
    assert result.cells == len(jk) == 42 and not len(result.unreached)


def test_cells_beyond_reach_are_reported_unreached():
    """The panel runs along x out to 1.1 m: the TCP 0.10 m above it is past the arm's reach there (its
    distance from the shoulder J2 > 0.316 + 0.384 + 0.088 + 0.107 + 0.10 m)."""
    jk, points, normals = panel(0.45, 1.11, -0.03, 0.03, 0.20)
    result = oracle.continuation(jk, points, normals, OFFSET, ALPHA, TOOL)
    shoulder = np.array([0.0, 0.0, 0.333])
    far = np.linalg.norm(points + OFFSET * normals - shoulder, axis=1) > 0.316 + 0.384 + 0.088 + 0.107 + 0.10
    assert far.any() and result.connected > 0
    assert set(np.flatnonzero(far)) <= set(result.unreached)
    assert not result.all_connected and result.connected + len(result.unreached) == result.cells


def recheck(jk, points, normals, result, collides=None, dense: int = 0):
    """Every node and edge of `result` against the rule, with fk_single; returns the largest tilt (rad) on
    `dense` extra evenly spaced configurations per edge (0: none)."""
    targets = points + OFFSET * normals
    for q, c in zip(result.nodes, result.node_cell):
        t = independent.fk_single(q, TOOL)[2]
        assert np.all(q >= independent.Q_MIN + oracle.LIMIT_MARGIN) and np.all(q <= independent.Q_MAX - oracle.LIMIT_MARGIN)
        assert np.linalg.norm(t[:3, 3] - targets[c]) < oracle.POSITION_TOL
        assert -t[:3, 2] @ normals[c] >= math.cos(oracle.NODE_ALPHA_SHARE * ALPHA)
        assert collides is None or not collides(q)
    worst = 0.0
    for a, b in result.edges:
        ca, cb = result.node_cell[a], result.node_cell[b]
        assert np.abs(jk[ca] - jk[cb]).sum() <= 1, "an edge joins 4-neighbours or one cell's two nodes"
        qa, qb = result.nodes[a], result.nodes[b]
        assert np.max(np.abs(qb - qa)) <= oracle.MAX_STEP
        checked = [k / oracle.SAMPLES for k in range(1, oracle.SAMPLES)]
        extra = [k / (dense + 1) for k in range(1, dense + 1)]
        for s in checked + extra:
            q = qa + s * (qb - qa)
            n = (1 - s) * normals[ca] + s * normals[cb]
            tilt = math.acos(np.clip(-independent.fk_single(q, TOOL)[2][:3, 2] @ n / np.linalg.norm(n), -1, 1))
            if s in checked:
                assert tilt <= ALPHA + 1e-9
                assert collides is None or not collides(q)
            worst = max(worst, tilt)
    # the edges join every node into one tree over the connected cells
    root = list(range(len(result.nodes)))

    def find(i):
        while root[i] != i:
            i = root[i]
        return i

    for a, b in result.edges:
        root[find(a)] = find(b)
    assert len({find(i) for i in range(len(result.nodes))}) == 1
    assert len(set(result.node_cell)) == result.connected
    return worst


def test_the_connected_tree_obeys_the_edge_rule():
    jk, points, normals, result = reachable(False)
    # between the checked samples the tilt stays within alpha too (here: a panel, small steps)
    assert recheck(jk, points, normals, result, dense=20) <= ALPHA


def test_the_collision_check_holds_on_every_node_and_sample():
    jk, points, normals, result = reachable(True)
    assert result.connected > 0
    recheck(jk, points, normals, result, collides=below_table)
    free = reachable(False)[3]
    assert any(below_table(q) for q in free.nodes), "the stand-in check must bite for this test to mean anything"


def test_a_start_that_is_no_node_is_dropped():
    jk, points, normals = panel(0.40, 0.46, -0.03, 0.03, 0.20)
    far = (0, independent.READY.copy(), "not over cell 0")
    assert not oracle.is_node(far[1][None], points[:1] + OFFSET * normals[:1], normals[:1], TOOL, ALPHA)[0]
    result = oracle.continuation(jk, points, normals, OFFSET, ALPHA, TOOL, starts=[far])
    assert result.all_connected and result.start_label != far[2]


# Corpus cases on coarse cells (0.03 m) that the planner called infeasible when this test was written
# (a guard: a planner change that leaves them infeasible where the oracle connects them all fails here).
SMALL = ("cone_segment-reg-face_up", "wavy_panel-irr-noise-edge")


@pytest.mark.parametrize("name", SMALL)
def test_the_planner_is_not_infeasible_where_the_oracle_connects_every_cell(name, tmp_path):
    case = cases.with_cell(cases.CASES_BY_NAME[name], 0.03, 0.06)
    job = fc.load_job(cases.write_case(case, tmp_path / name))
    mesh = fc.load_mesh(job.mesh.file, units=job.mesh.units)
    config = job.to_config(mesh)
    result = fc.Planner(config).plan(mesh)
    if result.feasible:
        return
    vertices, faces = cases.world_mesh(case)
    verdict = oracle.check_plan(result, job, config, vertices, faces)
    assert not verdict.all_connected, (f"false infeasible: the oracle connects all {verdict.cells} cells from "
                                       f"{verdict.start_label}; the planner says: {result.reason}")
    assert verdict.connected > 0.5 * verdict.cells, "the oracle itself should reach most of these cells"
