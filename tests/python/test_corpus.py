"""The generated corpus (tests/corpus) against the planner, judged by checks that share no code with
its search: per case, the plan either succeeds end to end or is infeasible with a classified reason
(report.json infeasible_regions), never where the independent ladder graph finds a continuous motion,
and a feasible Stage B is always followed by a Stage D that plans. Plus tests of the checkers."""

from __future__ import annotations

import functools
import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

import freecover_cpp as fc
from freecover_cpp.outputs import write_outputs

from corpus import cases, independent, ladder, placements, shapes

ALPHA = math.radians(10)
REGION_KINDS = {"no_configuration_within_alpha", "not_connected", "collision"}

# A fast subset: each surface type, upright (tool horizontal), face up, yawed, noisy and irregular, mm;
# coarse cells and passes so that the whole file runs in about a minute on two cores.
FAST = [cases.with_cell(cases.CASES_BY_NAME[name], 0.03, 0.06) for name in (
    "wavy_panel-reg-upright",
    "bulged_panel-reg-face_up",
    "wavy_panel-irr-face_up",
    "half_bell-irr-noise-yawed",
    "cove_corner-reg-face_up-mm",
)]


# Open gaps of the guarantee "Stage B feasible => the timed trajectory plans" (issue 13), each with what
# fails, as strict xfails: a fix makes these tests fail until the entry is removed. None is open: the
# timed curve keeps to the straight joint motions Stage B checked (path/joint_curve.hpp).
KNOWN_GAPS: dict = {}


def fast_cases():
    return [pytest.param(c.name, id=c.name, marks=[pytest.mark.xfail(strict=True, reason=KNOWN_GAPS[c.name])]
                         if c.name in KNOWN_GAPS else []) for c in FAST]


@functools.lru_cache(maxsize=None)
def planned(name: str, root: str):
    """(job, result, report.json) of a FAST case, planned once per session."""
    case = next(c for c in FAST if c.name == name)
    job_path = cases.write_case(case, Path(root) / name)
    job = fc.load_job(job_path)
    mesh = fc.load_mesh(job.mesh.file, units=job.mesh.units)
    config = job.to_config(mesh)
    result = fc.Planner(config).plan(mesh)
    out = write_outputs(job.output, job, mesh, config.robot, result, figures=False, config=config)
    return job, result, json.loads((out / "report.json").read_text())


@functools.lru_cache(maxsize=None)
def ladder_verdict(name: str, root: str):
    """The ladder over the planner's waypoints (when Stage C ran) or over rasters of the grid."""
    job, result, _ = planned(name, root)
    if len(result.wp_points):
        candidates = [(result.wp_points, result.wp_normals)]
    else:
        step = max(1, round(job.task.pattern.spacing / min(job.task.cell)))
        candidates = []
        for along_v in (True, False):
            order = ladder.grid_raster(result.cell_jk, step, along_v)
            candidates.append((np.asarray(result.cell_points)[order], np.asarray(result.cell_normals)[order]))
    verdict = None
    for points, normals in candidates:
        verdict = ladder.plan_ladder(points, normals, job.task.offset, ALPHA, job.robot.tool.matrix())
        if verdict.ok:
            break
    return verdict


@pytest.fixture(scope="session")
def corpus_dir(tmp_path_factory) -> str:
    return str(tmp_path_factory.mktemp("corpus"))


@pytest.mark.parametrize("name", fast_cases())
def test_case_plans_or_is_classified_infeasible(name, corpus_dir):
    _, result, report = planned(name, corpus_dir)
    assert report["grid"]["cells"] > 20, "the case's grid is too small to say anything"
    if result.feasible:
        assert report["path"] is not None and len(result.traj_time) > 0
        return
    regions = report.get("infeasible_regions")
    assert regions, f"{name}: infeasible ({result.failed_stage}: {result.reason}) without infeasible_regions"
    for region in regions:
        assert region["kind"] in REGION_KINDS, region
        assert region["cells"], region
        assert isinstance(region["evidence"], dict) and region["evidence"], region
        if region["kind"] == "not_connected" and "cell_a" in region["evidence"]:
            # the blocking pair: two neighbouring cells by [j, k], one of them in the region, and the
            # joint that would move too far or the constraint the straight motion fails
            evidence = region["evidence"]
            assert evidence["cell_a"] in region["cells"] or evidence["cell_b"] in region["cells"], region
            assert "joint_name" in evidence or evidence.get("constraint") not in (None, "none"), region


@pytest.mark.parametrize("name", fast_cases())
def test_case_never_infeasible_where_the_ladder_moves(name, corpus_dir):
    _, result, _ = planned(name, corpus_dir)
    if result.feasible:
        return
    verdict = ladder_verdict(name, corpus_dir)
    assert not verdict.ok, (f"{name}: the planner says infeasible ({result.failed_stage}: {result.reason}) but the "
                            f"ladder graph finds a continuous motion (max joint step {verdict.max_joint_step:.2f} rad)")


@pytest.mark.parametrize("name", fast_cases())
def test_case_stage_b_feasible_means_stage_d_plans(name, corpus_dir):
    _, result, _ = planned(name, corpus_dir)
    assert result.failed_stage not in ("path", "timing"), (
        f"{name}: Stage B found the surface feasible, then Stage D failed: {result.reason}")


def plan_case(case: cases.Case, directory: Path):
    """(job, config, result) of `case` planned end to end, its job written into `directory`."""
    job = fc.load_job(cases.write_case(case, directory / case.name))
    mesh = fc.load_mesh(job.mesh.file, units=job.mesh.units)
    config = job.to_config(mesh)
    return job, config, fc.Planner(config).plan(mesh)


def assert_plans_on_steps_of_g(config, result):
    """Planned end to end, every edge of G within the joint step (a walk on G is a continuous motion)."""
    assert result.feasible, result.reason
    assert len(result.traj_time) > 0
    q, edges = np.asarray(result.cell_q), np.asarray(result.edges)
    assert np.abs(q[edges[:, 0]] - q[edges[:, 1]]).max() <= config.path.max_joint_step + 1e-9


# The irregular triangulation has two sliver faces (a MeshWarning, which the suite turns into an error).
@pytest.mark.filterwarnings("ignore::freecover_cpp.mesh_io.MeshWarning")
def test_a_row_cut_off_in_the_start_posture_joins_it_along_the_self_motion(corpus_dir):
    # cone_segment-irr-upright_side: the growth from the start holds panda_joint6 at its upper limit over
    # the middle rows, a posture from which no step reaches row j = 0 (panda_joint5 about 3 rad away:
    # infeasible until 2026-12-21, although the ladder graph finds a motion). Stage B regrows from row 0
    # as a patch of G whose nodes drift along the self-motion toward the start's: one G holds both.
    case = cases.CASES_BY_NAME["cone_segment-irr-upright_side"]
    job, config, result = plan_case(case, Path(corpus_dir) / "posture")
    assert_plans_on_steps_of_g(config, result)
    q, jk = np.asarray(result.cell_q), np.asarray(result.cell_jk)
    upper = np.asarray(config.robot.limits.upper)[5]
    at_limit = q[:, 5] >= upper - 0.05  # Stage B keeps its nodes 0.03 rad inside the limits
    row0 = jk[:, 0] == 0
    assert at_limit.sum() >= 10 and np.all(q[row0, 5] < upper - 1.0), (q[row0, 5], at_limit.sum())
    # every node of row 0 aims at its cell within alpha, by the corpus's own kinematics
    tcp = independent.fk(q[row0], job.robot.tool.matrix())
    spot = tcp[:, :3, 3] + job.task.offset * tcp[:, :3, 2]
    normals = np.asarray(result.cell_normals)[row0]
    assert np.linalg.norm(spot - np.asarray(result.cell_points)[row0], axis=1).max() <= 0.5 * np.hypot(*job.task.cell)
    tilt = np.arccos(np.clip(-np.einsum("ij,ij->i", tcp[:, :3, 2], normals), -1, 1))
    assert tilt.max() <= ALPHA + 1e-9


@pytest.mark.filterwarnings("ignore::freecover_cpp.mesh_io.MeshWarning")
def test_a_row_rescued_in_a_far_posture_is_rescued_again_nearest_its_neighbours(corpus_dir):
    # The noisy twin of the case above, in a placement of its own (seed 29, not in CASES): row 0 has no
    # step from the growth's row 1 (panda_joint6 at its limit there), and its rescue kept the first
    # seed's solution, panda_joint5 3 rad from row 1's, from which neither the regrowths nor the patches
    # join it (infeasible until 2026-12-21 while the ladder graph finds a motion, max step 0.33 rad).
    # Stage B grows and joins again with each rescued cell in its solution nearest its neighbour's node.
    case = cases.Case("cone_segment", irregular=True, noisy=True, placement="upright_side", seed=29)
    _, config, result = plan_case(case, Path(corpus_dir) / "nearest")
    assert_plans_on_steps_of_g(config, result)


@pytest.mark.filterwarnings("ignore::freecover_cpp.mesh_io.MeshWarning")
def test_a_patch_that_leaves_a_piece_in_a_third_posture_is_followed_by_further_patches(corpus_dir):
    # Random seed 1, case 20 (bench/corpus.py --random 30 --seed 1): the start's posture holds
    # panda_joint6 at its upper limit over columns 1-9 and leaves column 0 cut off (panda_joint5 2.6 rad
    # from column 1's), while the ladder graph finds a motion within 0.85 alpha. The patch grown from
    # column 0 joins all but 6 cells of column 9, still in the start's posture (infeasible until
    # 2026-12-21); further patches, each from the piece the last one left, join them.
    case = cases.random_cases(21, seed=1)[20]
    assert case.name == "cone_segment-irr-noise-upright~1.20"
    _, config, result = plan_case(case, Path(corpus_dir) / "chained")
    assert_plans_on_steps_of_g(config, result)
    assert np.all(np.asarray(result.cell_component) == 0)


@pytest.mark.filterwarnings("ignore::freecover_cpp.mesh_io.MeshWarning")
def test_no_start_in_the_start_posture_starts_from_diverse_seeds(corpus_dir):
    # wavy_panel-irr-upright_side in a placement of its own (seed 22, not in CASES): the IK from the
    # start posture (the ready pose, turned toward the cell) pins panda_joint6 at its upper limit on all 16
    # start candidates, while the independent IK reaches every cell ("no IK at the start cell" until
    # 2026-12-21). The first candidate's node now comes from the diverse seeds.
    case = cases.Case("wavy_panel", irregular=True, placement="upright_side", seed=22)
    _, config, result = plan_case(case, Path(corpus_dir) / "wide_start")
    assert_plans_on_steps_of_g(config, result)


# --- the checkers themselves -----------------------------------------------------------------------


def test_random_cases_are_new_reproducible_and_near_their_base_placement():
    drawn = cases.random_cases(12, seed=5)
    assert [c.name for c in drawn] == [c.name for c in cases.random_cases(12, seed=5)]
    assert {c.seed for c in drawn}.isdisjoint(c.seed for c in cases.CASES)
    assert not {c.name for c in drawn} & set(cases.CASES_BY_NAME)
    for case in drawn:
        moved = placements.PLACEMENTS[case.placement]
        base = placements.PLACEMENTS[case.placement.split("~")[0]]
        assert np.abs(np.subtract(moved.centre, base.centre)).max() <= 0.05
        assert abs(moved.yaw_deg - base.yaw_deg) <= 25
        assert (moved.facing, moved.up, moved.horizontal_facing) == (base.facing, base.up, base.horizontal_facing)


def test_independent_fk_matches_freecover_and_panda_md():
    robot = fc.RobotModel.builtin("panda")
    rng = np.random.default_rng(7)
    for q in rng.uniform(independent.Q_MIN, independent.Q_MAX, (25, 7)):
        np.testing.assert_allclose(independent.fk(q), robot.fk(q), atol=1e-9)
    t0 = independent.fk(np.zeros(7))  # panda.md: flange at (0.088, 0, 0.926), z straight down
    np.testing.assert_allclose(t0[:3, 3], [0.088, 0, 0.926], atol=1e-12)
    np.testing.assert_allclose(t0[:3, 2], [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(robot.limits.lower, independent.Q_MIN)
    np.testing.assert_allclose(robot.limits.upper, independent.Q_MAX)


def test_independent_jacobian_is_the_derivative_of_fk():
    q = np.array([0.3, -0.4, 0.2, -2.0, 0.5, 1.8, -0.3])
    tool = independent.default_tool()
    j, t = independent.jacobian(q[None], tool)
    h = 1e-6
    for i in range(7):
        dq = np.zeros(7)
        dq[i] = h
        tp = independent.fk(q + dq, tool)
        np.testing.assert_allclose((tp[:3, 3] - t[0, :3, 3]) / h, j[0, :3, i], atol=1e-5)
        omega = (tp[:3, :3] - t[0, :3, :3]) / h @ t[0, :3, :3].T
        np.testing.assert_allclose([omega[2, 1], omega[0, 2], omega[1, 0]], j[0, 3:, i], atol=1e-5)


def test_independent_ik_finds_a_known_reachable_pose():
    tool = independent.default_tool()
    q_known = np.array([0.4, 0.1, -0.3, -1.9, 0.2, 2.1, 0.6])
    target = independent.fk(q_known, tool)
    seeds = independent.diverse_seeds(target[:3, 3], 6)
    q, ok = independent.solve_poses(np.repeat(target[None], len(seeds), 0), seeds, tool)
    assert ok.any()
    np.testing.assert_allclose(independent.fk(q[np.argmax(ok)], tool), target, atol=2e-4)
    # the same TCP as a cell: point = TCP - offset * normal, normal = -tool z
    normal = -target[:3, 2]
    cell = independent.reach_cell(target[:3, 3] - 0.1 * normal, normal, 0.1, ALPHA, tool)
    assert cell.reachable and cell.position_error < 1e-4 and cell.tilt <= ALPHA
    far = independent.reach_cell(np.array([1.6, 0.0, 0.3]), np.array([-1.0, 0, 0]), 0.1, ALPHA, tool, n_seeds=3)
    assert not far.reachable and far.position_error > 0.3


def _face_up_line(x: float, y0: float, y1: float, step: float = 0.01):
    ys = np.arange(y0, y1 + 1e-9, step)
    points = np.column_stack([np.full(len(ys), x), ys, np.full(len(ys), 0.12)])
    return points, np.tile([0.0, 0.0, 1.0], (len(ys), 1))


def test_ladder_finds_a_path_on_an_easy_line():
    points, normals = _face_up_line(0.5, -0.1, 0.1)
    result = ladder.plan_ladder(points, normals)
    assert result.ok and result.joints.shape == (len(points), 7)
    assert result.max_joint_step <= 0.35
    tcp = independent.fk(result.joints, independent.default_tool())
    np.testing.assert_allclose(tcp[:, :3, 3], points + 0.1 * normals, atol=1e-4)
    tilt = np.arccos(np.clip(-np.einsum("ij,ij->i", tcp[:, :3, 2], normals), -1, 1))
    assert tilt.max() <= ALPHA + 1e-6


def test_ladder_reports_where_it_breaks():
    points, normals = _face_up_line(0.5, -0.05, 0.05)
    out_of_reach = points.copy()
    out_of_reach[6:, 0] += 0.9  # x = 1.4 m: no configuration at all from waypoint 6 on
    result = ladder.plan_ladder(out_of_reach, normals)
    assert not result.ok and result.break_index == 6 and result.reason == "no_ik"
    jump = np.vstack([points[:3], points[:3] + [0.0, 0.45, 0.0]])  # each reachable, 0.45 m apart
    result = ladder.plan_ladder(jump, normals[:6])
    assert not result.ok and result.break_index == 3 and result.reason == "not_connected"


def test_grid_raster_visits_every_scan_line_in_small_steps():
    jk = np.array([(j, k) for j in range(7) for k in range(5) if (j, k) != (6, 0)])
    order = ladder.grid_raster(jk, 3)
    rows = jk[order]
    assert {0, 3, 6} <= set(rows[:, 0])
    assert all(np.abs(np.diff(rows, axis=0)).max(axis=1) <= 1)  # neighbouring cells only
    assert all(set(map(tuple, jk[jk[:, 0] == j])) <= set(map(tuple, rows)) for j in (0, 3, 6))


@pytest.mark.parametrize("family", sorted(shapes.FAMILIES))
@pytest.mark.parametrize("triangulation", [shapes.REGULAR, shapes.IRREGULAR], ids=["reg", "irr"])
def test_shapes_map_onto_a_uv_grid_covering_them(family, triangulation):
    # S_f as the shape declares it maps the whole patch: the grid's cells cover its area (a cell
    # straddling the boundary counts when its centre lies inside, hence the margin either way)
    shape = shapes.make_shape(family, triangulation, seed=3)
    mesh = fc.Mesh(shape.vertices, shape.faces)
    grid = fc.build_uv_grid(mesh, shape.surface_type, frame=shape.frame, cell=(0.02, 0.02))
    tri = shape.vertices[shape.faces]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1).sum()
    assert 0.85 <= len(grid) * 0.02 * 0.02 / area <= 1.1


def test_noise_moves_vertices_along_their_normals_by_sigma():
    clean = shapes.make_shape("half_bell", shapes.IRREGULAR, seed=5)
    noisy = shapes.make_shape("half_bell", shapes.IRREGULAR, noise=cases.NOISE, seed=5)
    delta = noisy.vertices - clean.vertices
    along = np.einsum("ij,ij->i", delta, shapes.vertex_normals(clean.vertices, clean.faces))
    np.testing.assert_allclose(np.linalg.norm(delta, axis=1), np.abs(along), atol=1e-12)
    assert 0.8 * cases.NOISE < along.std() < 1.2 * cases.NOISE


def test_write_case_jobs_load_and_mm_matches_m(tmp_path):
    m_case = cases.CASES_BY_NAME["cove_corner-reg-face_up-mm"]
    for case in (m_case, cases.Case("cove_corner", placement="face_up")):
        job = fc.load_job(cases.write_case(case, tmp_path / case.name))
        mesh = fc.load_mesh(job.mesh.file, units=job.mesh.units)
        world = np.asarray(mesh.vertices) @ job.mesh.pose.matrix()[:3, :3].T + job.mesh.pose.matrix()[:3, 3]
        want = cases.world_mesh(case)[0]  # a reader may reorder (STL: merge) the vertices
        assert cKDTree(want).query(world)[0].max() < 1e-6 and cKDTree(world).query(want)[0].max() < 1e-6
        np.testing.assert_allclose(job.surface.frame.matrix(job.mesh.scale)[:3, 3], case.make_shape().frame[:3, 3])
    assert len(cases.CASES) >= 20 and len({c.name for c in cases.CASES}) == len(cases.CASES)


def test_placements_put_the_working_side_as_asked():
    shape = shapes.make_shape("wavy_panel")
    for name in ("face_up", "upright"):
        placement = placements.PLACEMENTS[name]
        xyz, rpy = placements.pose_of(shape, placement)
        r = placements.rotation_from_rpy(rpy)
        facing = r @ shape.facing
        want = [0, 0, 1] if name == "face_up" else -np.array([*placement.centre[:2], 0]) / np.hypot(*placement.centre[:2])
        assert facing @ np.asarray(want, float) > 0.99
        np.testing.assert_allclose(r @ shape.vertices.mean(0) + xyz, placement.centre, atol=1e-9)


def test_the_corpus_table_cuts_a_reason_at_a_word_boundary():
    """bench/corpus.py shortens reasons for its table; a cut inside "4.324 mm" read as "4.324 m..."."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("bench_corpus", Path(__file__).resolve().parents[2] / "bench" / "corpus.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    reason = ("collision: panda_link6 and part at waypoint 158 (t = 32.34 s): they come within 4.324 mm, "
              "less than the 5.1 mm required")
    text = bench.outcome({"feasible": False, "failed_stage": "collision", "reason": reason})
    assert text.startswith("infeasible (collision): collision: panda_link6 and part")
    assert text.endswith("...") and len(text) <= len("infeasible (collision): ") + 90
    shown = text[len("infeasible (collision): "):-3]
    assert reason.startswith(shown) and reason[len(shown)] == " "  # whole words only
    assert "4.324 m" not in text or "4.324 mm" in text
    assert bench.clip("short enough", 90) == "short enough"
