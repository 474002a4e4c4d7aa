"""Stage B's verdict is a guarantee: feasible means Stage D plans along G, infeasible says why (issue 13)."""

from __future__ import annotations

import numpy as np
import pytest

import freecover_cpp as fc
from freecover_cpp.examples import ARRANGEMENTS, EXAMPLES
from freecover_cpp.job import load_job

# Under pytest-xdist (scripts/test.sh) one worker runs this file:
# the twelve bundled plans are made once for all its tests.
pytestmark = pytest.mark.xdist_group("test_guarantee")

KINDS = {"no_configuration_within_alpha", "not_connected", "collision"}
JOBS = [(e.name, a) for e in EXAMPLES for a in sorted(ARRANGEMENTS)]


def _plan(name: str, arrangement: int):
    example = next(e for e in EXAMPLES if e.name == name)
    job = load_job(example.job(arrangement))
    mesh = fc.load_mesh(job.mesh.file, units=job.mesh.units)
    config = job.to_config(mesh)
    # The arm's kinematic reach and continuity, as issue 13 states its target (with collisions on below).
    config.collision.enabled = False
    return job, config, fc.Planner(config).plan(mesh)


def _spots(config, offset, joints):
    """The point `offset` along the tool axis of each configuration (base frame)."""
    tcp = np.array([config.robot.fk(q) @ np.asarray(config.tool) for q in joints])
    return tcp[:, :3, 3] + offset * tcp[:, :3, 2]


@pytest.fixture(scope="module")
def bundled():
    return {key: _plan(*key) for key in JOBS}


@pytest.mark.parametrize("key", JOBS, ids=lambda k: f"{k[0]}-arr{k[1]}")
def test_feasible_stage_b_means_stage_d_plans_along_g(bundled, key):
    job, config, result = bundled[key]
    if result.failed_stage == "feasibility":
        regions = result.infeasible_regions
        assert regions, result.reason
        for region in regions:
            assert region["kind"] in KINDS
            assert region["evidence"], region
        return
    assert result.failed_stage not in ("path", "timing"), result.reason
    # Stage D is the walk on G the pattern takes: each waypoint's configuration is its cell's node (the
    # run-outs past the part's edge, off_part, extend the passes after Stage D and have no cell), or that
    # node smoothed along motions that keep its spray spot (0.1 mm) before timing.
    on_part = np.asarray(result.wp_off_part) == 0
    cells = np.asarray(result.wp_cell)[on_part]
    joints, nodes = np.asarray(result.joints)[on_part], np.asarray(result.cell_q)[cells]
    if result.path_smoothing_refused:
        np.testing.assert_array_equal(joints, nodes)
    else:
        moved = np.linalg.norm(_spots(config, job.task.offset, joints) - _spots(config, job.task.offset, nodes), axis=1)
        assert moved.max() <= 1e-4 + 1e-9, moved.max()
    edges = {tuple(sorted(e)) for e in np.asarray(result.edges).tolist()}
    for a, b in zip(cells[:-1], cells[1:]):
        assert a == b or tuple(sorted((int(a), int(b)))) in edges
    # Any waypoint, the first included, may tilt within alpha (never beyond it); the planner has judged
    # every timed sample on the part too (a tilt over alpha there fails the plan at the path stage).
    assert np.max(np.degrees(np.asarray(result.psi)[on_part])) <= job.task.max_angle_deg + 1e-9
    assert result.feasible, result.reason


def test_at_most_one_bundled_arrangement_is_infeasible(bundled):
    failed = {key: r.reason for key, (job, config, r) in bundled.items() if not r.feasible}
    assert len(failed) <= 1, failed


@pytest.mark.parametrize("arrangement", sorted(ARRANGEMENTS))
def test_with_collisions_on_feasible_stage_b_means_the_timed_samples_are_clear(arrangement):
    # The concave corner, where the wrist works within a few cm of the walls: Stage B's margins cover the
    # motion between its checked configurations and the timed curve's departure from them, so a plan it
    # finds feasible never fails the timed samples' collision check; an infeasible one names the bodies.
    example = next(e for e in EXAMPLES if e.name == "corner")
    job = load_job(example.job(arrangement))
    mesh = fc.load_mesh(job.mesh.file, units=job.mesh.units)
    config = job.to_config(mesh)
    assert config.collision.enabled
    result = fc.Planner(config).plan(mesh)
    assert result.failed_stage != "collision", result.reason
    if result.failed_stage == "feasibility":
        assert any(region["kind"] == "collision" for region in result.infeasible_regions), result.reason
        return
    assert result.feasible, result.reason
