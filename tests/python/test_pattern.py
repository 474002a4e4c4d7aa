"""Pattern placement from Python: plan_pattern on a uv grid, its arrays, options and errors."""
from types import SimpleNamespace

import numpy as np
import pytest

import freecover_cpp as fc

CELL = 0.01
SPACING = 0.03


def wall(width, height, step=0.05):
    """A flat wall in the xz-plane, x in [0, width], z in [0, height]: an SoT with a rectangular uv domain."""
    nx, nz = round(width / step), round(height / step)
    xs, zs = np.meshgrid(np.linspace(0, width, nx + 1), np.linspace(0, height, nz + 1), indexing="ij")
    vertices = np.column_stack([xs.ravel(), np.zeros(xs.size), zs.ravel()])
    faces = []
    for i in range(nx):
        for k in range(nz):
            a, b, c, d = i * (nz + 1) + k, (i + 1) * (nz + 1) + k, (i + 1) * (nz + 1) + k + 1, i * (nz + 1) + k + 1
            faces += [[a, b, c], [a, c, d]]
    return SimpleNamespace(vertices=vertices, faces=np.array(faces, dtype=np.int32))


@pytest.fixture(scope="module")
def grid():
    return fc.build_uv_grid(wall(0.4, 0.2), "SoT", cell=(CELL, CELL))


def test_raster_auto_picks_the_direction_with_fewest_passes(grid):
    r = fc.plan_pattern(grid, spacing=SPACING)
    assert r.ok, r.reason
    assert r.num_passes == 7  # u (height) spans 0.2 m: lines along v, the long side
    assert r.direction_deg == pytest.approx(90.0)
    assert r.breaks == 0 and r.pieces == 1 and r.uncovered == 0
    m = len(r)
    assert r.cells.shape == (m,) and r.passes.shape == (m,) and r.connecting.shape == (m,)
    assert r.uv.shape == (m, 2) and r.points.shape == (m, 3) and r.normals.shape == (m, 3)
    steps = np.abs(np.diff(r.uv, axis=0))
    assert np.all(np.isclose(steps.sum(axis=1), CELL) & np.isclose(steps.min(axis=1), 0.0)), "4-neighbour steps"
    np.testing.assert_allclose(np.linalg.norm(r.normals, axis=1), 1.0)
    np.testing.assert_allclose(r.points[:, 1], 0.0, atol=1e-9)  # on the wall
    assert sorted(set(r.passes.tolist())) == list(range(7))
    assert len(r.direction_checks) == 1 and r.direction_checks[0].valid  # fewest lines first, and it passes


def test_edges_restrict_the_steps(grid):
    """With G = the steps of one raster, another direction may only walk those links; other cells drop out."""
    first = fc.plan_pattern(grid, edges=None, spacing=SPACING, direction_deg=0.0)
    assert first.ok and first.direction_deg == pytest.approx(0.0)
    g = np.unique(np.sort(np.column_stack([first.cells[:-1], first.cells[1:]]), axis=1), axis=0)
    r = fc.plan_pattern(grid, edges=g, spacing=SPACING, direction_deg=90.0)
    linked = {tuple(e) for e in g.tolist()}
    steps = np.sort(np.column_stack([r.cells[:-1], r.cells[1:]]), axis=1)
    # (a lone pass step is doubled, the same cell twice, so that it runs out along its line both ways)
    assert all(tuple(e) in linked for e in steps.tolist() if e[0] != e[1])
    assert r.excluded == len(grid) - len(set(first.cells.tolist()))
    assert not r.ok and "not connected" in r.reason


def test_spiral_kinds_by_name_and_enum(grid):
    for kind in ("spiral", fc.PatternKind.DualSpiral):
        r = fc.plan_pattern(grid, kind=kind, spacing=SPACING)
        assert not r.ok and "does not fit" in r.reason  # a 2:1 rectangle is no spiral domain
        assert r.breaks > 0


def test_check_direction(grid):
    assert fc.check_direction(grid, SPACING, 0.0).valid
    assert fc.check_direction(grid, SPACING, 90.0).lines == 7


def test_options_and_errors(grid):
    o = fc.PatternOptions()
    o.kind = "dual_spiral"
    o.direction = 0.5
    assert o.kind == fc.PatternKind.DualSpiral
    assert "dual_spiral" in repr(o)
    with pytest.raises(fc.InvalidInputError, match="zigzag"):
        fc.plan_pattern(grid, kind="zigzag")
    with pytest.raises(fc.InvalidInputError, match="spacing"):
        fc.plan_pattern(grid, spacing=0.001)
    with pytest.raises(fc.InvalidInputError, match=r"\(E, 2\)"):
        fc.plan_pattern(grid, edges=np.zeros((3, 3), dtype=int))
    with pytest.raises(fc.InvalidInputError, match="outside"):
        fc.plan_pattern(grid, edges=np.array([[0, 10**6]]))
