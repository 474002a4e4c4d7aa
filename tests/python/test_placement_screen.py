"""The IK screen `place` runs before a candidate's full plan (reach_screen.py): it must never reject a
placement that plans, it must reject some that do not (else it saves nothing), and it must pick the
tool side the planner picks. And the verdict-only Stage B `place` plans candidates with: the full
search's yes with the same result, its no with less work."""

from __future__ import annotations

import dataclasses
import itertools
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import freecover_cpp as fc
from freecover_cpp import examples, placement
from freecover_cpp.job import load_job
from freecover_cpp.reach_screen import tool_side_sign

from corpus import cases


def screen_and_plan(ctx: placement.SearchContext, candidates):
    """(screen verdict, plan result) for each candidate within the reach bound."""
    unscreened = dataclasses.replace(ctx, screen=None)

    def one(c):
        job = ctx.job_at(c)
        config = job.to_config()
        if placement.rejection(unscreened, job, config) is not None:
            return None
        return ctx.screen.check(config, ctx.mesh.vertices, ctx.mesh.faces), fc.Planner(config).plan(ctx.mesh)

    with ThreadPoolExecutor(2) as pool:
        return [r for r in pool.map(one, candidates) if r is not None]


def grid(xs, ys, yaws, z):
    return [placement.Candidate(x, y, z, yaw, 0) for yaw, x, y in itertools.product(yaws, xs, ys)]


# One surface of each type: the bundled cone (SoR, its cells coarsened to 2 cm so that it plans fast)
# and two corpus shapes (SoT, SoTR) nobody tuned the screen on.
@pytest.mark.parametrize("source", ["cone", "concave_trough-irr-noise-face_up", "bent_channel-reg-noise-yawed"])
def test_the_screen_passes_every_candidate_that_plans_and_rejects_some_that_do_not(source, tmp_path):
    if source in cases.CASES_BY_NAME:
        job = load_job(cases.write_case(cases.CASES_BY_NAME[source], tmp_path / source))
    else:
        job = load_job(next(e for e in examples.EXAMPLES if e.name == source).job(1))
        job = dataclasses.replace(job, task=dataclasses.replace(job.task, cell=(0.02, 0.02)))
    ctx = placement.load_context(job)
    z = float((ctx.mesh.vertices @ job.mesh.pose.matrix()[:3, :3].T)[:, 2].min() + job.mesh.pose.xyz[2])
    outcomes = screen_and_plan(ctx, grid((0.35, 0.6, 0.85), (-0.25, 0.0, 0.25), (0.0, 180.0), z))
    planned = [verdict for verdict, result in outcomes if result.feasible]
    rejected = [result for verdict, result in outcomes if verdict is not None]
    assert planned, "no candidate plans: the comparison would show nothing"
    assert all(verdict is None for verdict in planned)  # the screen passes every placement that plans
    assert rejected and not any(r.feasible for r in rejected)
    assert len(rejected) >= len(outcomes) // 4  # a screen that rejects next to nothing is not worth running


def test_the_screen_moves_the_grid_built_once_in_the_part_frame(tmp_path):
    job = load_job(cases.write_case(cases.CASES_BY_NAME["cove_corner-reg-yawed"], tmp_path / "case"))
    ctx = placement.load_context(job)
    result = fc.Planner(job.to_config()).plan(ctx.mesh)
    pose = job.mesh.pose.matrix()
    moved = ctx.screen.points @ pose[:3, :3].T + pose[:3, 3]
    planned = np.asarray(result.cell_points)
    assert moved.shape == planned.shape
    assert np.abs(moved - planned).max() < 1e-6  # the planner's Stage A, in the world frame


def test_the_screen_takes_the_tool_side_the_planner_takes(plate_job, plate_mesh):
    job = load_job(plate_job)
    assert job.surface.tool_side == "auto"
    ctx = placement.SearchContext(job, placement.MeshArrays(plate_mesh.vertices, plate_mesh.faces))
    signs = set()
    for yaw in (0.0, 90.0, 180.0):
        config = ctx.job_at(placement.Candidate(0.55, 0.0, 0.2, yaw, 0)).to_config()
        pose = np.asarray(config.mesh_pose)
        sign = tool_side_sign(config, plate_mesh.vertices @ pose[:3, :3].T + pose[:3, 3], plate_mesh.faces)
        assert sign == fc.Planner(config).plan(plate_mesh).normal_sign
        signs.add(sign)
    assert signs == {-1, 1}  # turned around, the plate shows the robot its other side


def stage_b(ctx: placement.SearchContext, c: placement.Candidate, verdict_only: bool):
    """Stage B alone at candidate c (the plan cancelled as the pattern starts): (yes, pairs checked, cell_q)."""
    config = ctx.job_at(c).to_config()
    config.feasibility.verdict_only = verdict_only
    stages = []
    r = fc.Planner(config).plan(ctx.mesh, progress=lambda stage, fraction: stages.append(stage),
                                cancel=lambda: "pattern" in stages)
    return r.failed_stage != "feasibility", dict(r.feasibility_stats)["pairs_checked"], np.asarray(r.cell_q)


def test_verdict_only_stage_b_says_what_the_full_search_says_and_stops_sooner_on_a_no():
    """The bundled corner (SoTR, 1352 cells) at three placements: one that plans, one whose region is cut
    off (the full search regrows from it, in vain), one mostly out of reach (the full search tries IK at
    every cell)."""
    job = load_job(next(e for e in examples.EXAMPLES if e.name == "corner").job(1))
    ctx = placement.load_context(job)
    z = placement.default_space(job, ctx.mesh.vertices, job.robot_model()).heights[0]
    outcomes = []
    for x, y in [(0.5, 0.0), (0.35, -0.2), (0.8, 0.4)]:
        c = placement.Candidate(x, y, z, 0.0, 0)
        full, quick = stage_b(ctx, c, False), stage_b(ctx, c, True)
        assert quick[0] == full[0], (x, y)
        if full[0]:  # the same search: the same configurations everywhere
            assert quick[1] == full[1]
            np.testing.assert_array_equal(quick[2], full[2])
        else:
            assert quick[1] <= full[1]
        outcomes.append((full[0], quick[1] < full[1]))
    # A yes and a no among them, and a no found with fewer pair checks (no regrowth; the rescue that
    # stops at its first unreached cell saves IK calls, which pairs do not count).
    assert (True, False) in outcomes and (False, True) in outcomes, outcomes
