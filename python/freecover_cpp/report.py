"""The run's figures: the flattened uv grid with the pattern (paper Fig. 10) and a 3D view of the
mesh, the pattern and the TCP path (Fig. 11). Drawn on matplotlib Figure objects with the Agg
canvas, without pyplot, so no global backend state is touched."""

from __future__ import annotations

import os

import numpy as np
from matplotlib.collections import PolyCollection
from matplotlib.colors import to_rgba, to_rgba_array
from matplotlib.figure import Figure
from matplotlib.patches import Patch

UNREACHED_COLOUR = "#b0b0b0"
# Component 0 (the start cell's) in blue as in the paper; further components in other hues.
COMPONENT_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22")
MAX_LEGEND_COMPONENTS = 5
APPROACH_ARROWS = 12


def _cell_squares(uv: np.ndarray, du: float, dv: float) -> np.ndarray:
    """(N, 4, 2) corners of each cell, shrunk a little so the grid lines show."""
    hu, hv = 0.45 * du, 0.45 * dv
    offsets = np.array([(-hu, -hv), (hu, -hv), (hu, hv), (-hu, hv)])
    return uv[:, None, :] + offsets[None, :, :]


def _c0_length(c0: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(c0, axis=0), axis=1).sum()) if len(c0) > 1 else 0.0


def plot_uv_grid(job, result) -> Figure:
    """The uv grid: cells coloured by component (unreached grey), the uv boundary, curve C_0
    (u = 0, v from 0 to its length), and the pattern in red with its start and end."""
    fig = Figure(figsize=(8, 6.5), dpi=110, layout="constrained")
    ax = fig.add_subplot()
    uv = np.asarray(result.cell_uv, dtype=float).reshape(-1, 2)
    component = np.asarray(result.cell_component, dtype=int)
    ax.add_collection(PolyCollection(_cell_squares(uv, result.du, result.dv), facecolors=_cell_colours(component), edgecolors="none"))

    legend = _component_legend(component)
    for i, polygon in enumerate(result.uv_boundary):
        loop = np.vstack([polygon, polygon[:1]])
        ax.plot(loop[:, 0], loop[:, 1], color="black", linewidth=0.8, label="uv boundary" if i == 0 else None)
    c0_length = _c0_length(np.asarray(result.c0))
    if c0_length > 0:
        ax.plot([0, 0], [0, c0_length], color="gold", linewidth=3, solid_capstyle="butt", label="curve $C_0$ (u = 0)")
    wp = np.asarray(result.wp_uv, dtype=float).reshape(-1, 2)
    if len(wp):
        ax.plot(wp[:, 0], wp[:, 1], color="red", linewidth=1.2, label=f"pattern ({len(wp)} waypoints)")
        ax.plot(*wp[0], marker="o", color="green", markersize=8, linestyle="none", label="pattern start")
        ax.plot(*wp[-1], marker="s", color="darkred", markersize=7, linestyle="none", label="pattern end")
    _mark_uncovered(ax, uv, result)
    start = int(result.feasibility_stats.get("start_cell", -1)) if result.feasibility_stats else -1
    if 0 <= start < len(uv):
        ax.plot(*uv[start], marker="*", color="black", markersize=12, linestyle="none", label="search start cell")

    handles, _ = ax.get_legend_handles_labels()
    ax.legend(handles=legend + handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    ax.set_xlabel("u [m]")
    ax.set_ylabel("v [m]")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.margins(0.03)
    ax.grid(True, linewidth=0.3, alpha=0.5)
    verdict = "feasible" if result.feasible else f"infeasible ({result.failed_stage or 'unknown stage'})"
    ax.set_title(
        f"{job.surface.type} uv grid: {len(uv)} cells of {result.du * 100:g} x {result.dv * 100:g} cm, "
        f"{result.num_components} component(s), {verdict}",
        fontsize=10,
    )
    return fig


def _mark_uncovered(ax, uv: np.ndarray, result) -> None:
    """Cells farther than omega/2 (+ half a cell diagonal) from every spray pass, crossed in magenta."""
    missed = np.asarray(result.pattern_uncovered_cells, dtype=int)
    if len(missed):
        ax.plot(uv[missed, 0], uv[missed, 1], marker="x", color="magenta", markersize=5, linestyle="none",
                label=f"uncovered: {len(missed)} cells > {result.pattern_coverage_radius * 1000:.1f} mm from a pass")


def _cell_colours(component: np.ndarray) -> np.ndarray:
    """RGBA per cell: its component's colour, grey when unreached."""
    colours = to_rgba_array(COMPONENT_COLOURS)[np.maximum(component, 0) % len(COMPONENT_COLOURS)]
    colours[component < 0] = to_rgba(UNREACHED_COLOUR)
    return colours


def _component_legend(component: np.ndarray):
    ids, counts = np.unique(component, return_counts=True)
    entries = []
    for cid, count in zip(ids, counts):
        if cid < 0:
            continue
        if len(entries) == MAX_LEGEND_COMPONENTS:
            entries.append(Patch(color="white", label=f"... {int((ids >= 0).sum()) - MAX_LEGEND_COMPONENTS} more"))
            break
        name = "component 0 (start)" if cid == 0 else f"component {cid}"
        entries.append(Patch(color=COMPONENT_COLOURS[cid % len(COMPONENT_COLOURS)], label=f"{name}: {count} cells"))
    unreached = int((component < 0).sum())
    if unreached:
        entries.append(Patch(color=UNREACHED_COLOUR, label=f"unreached: {unreached} cells"))
    return entries


def plot_path(job, mesh, result) -> Figure:
    """3D view in the world frame: the mesh (grey), the pattern on it (red), the TCP path (blue)
    with a few approach vectors reaching the surface, and the robot base at the origin."""
    fig = Figure(figsize=(8, 7), dpi=110, layout="constrained")
    ax = fig.add_subplot(projection="3d")
    pose = job.mesh.pose.matrix()
    vertices = np.asarray(mesh.vertices) @ pose[:3, :3].T + pose[:3, 3]
    ax.plot_trisurf(
        vertices[:, 0], vertices[:, 1], vertices[:, 2], triangles=np.asarray(mesh.faces),
        color="#c8c8c8", alpha=0.7, linewidth=0.0, shade=True,
    )
    points = [vertices, np.zeros((1, 3))]
    h = np.asarray(result.wp_points, dtype=float).reshape(-1, 3)
    if len(h):
        ax.plot(h[:, 0], h[:, 1], h[:, 2], color="red", linewidth=1.0, label="pattern on the surface")
    poses = np.asarray(result.poses, dtype=float).reshape(-1, 4, 4)
    if len(poses):
        tcp, approach = poses[:, :3, 3], poses[:, :3, 2]
        points.append(tcp)
        ax.plot(tcp[:, 0], tcp[:, 1], tcp[:, 2], color="tab:blue", linewidth=1.0, label="TCP path")
        pick = np.unique(np.linspace(0, len(poses) - 1, APPROACH_ARROWS).astype(int))
        d = job.task.offset
        ax.quiver(*tcp[pick].T, *(approach[pick] * d).T, color="navy", linewidth=0.8, arrow_length_ratio=0.15,
                  label=f"approach vectors (d = {d:g} m)")
    _draw_slowdowns(ax, job, result)
    _mark_collision(ax, result, poses)
    ax.scatter([0], [0], [0], color="black", marker="^", s=60, label="robot base (world origin)")
    for axis, colour in zip(np.eye(3) * 0.1, ("red", "green", "blue")):
        ax.plot(*np.column_stack([np.zeros(3), axis]), color=colour, linewidth=2)
    _equal_axes(ax, np.vstack(points))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.view_init(elev=22, azim=-150)
    ax.legend(loc="upper left", fontsize=8)
    verdict = "feasible" if result.feasible else f"infeasible ({result.failed_stage})"
    ax.set_title(f"{job.surface.type}: {len(h)} waypoints, world frame, {verdict}", fontsize=10)
    return fig


def _draw_slowdowns(ax, job, result) -> None:
    """Where a joint limit holds the spray spot below 95 % of task.speed on a pass: the spot there
    (orange) and, at the slowest sample of each run, its speed and the limit."""
    spot = np.asarray(getattr(result, "traj_spot", np.zeros((0, 3))), dtype=float).reshape(-1, 3)
    if not len(spot) or not result.slowdowns:
        return
    t, speed = np.asarray(result.traj_time), np.asarray(result.traj_spot_speed)
    waypoint_time, spray = np.asarray(result.waypoint_time), np.asarray(result.traj_spray)
    for k, s in enumerate(result.slowdowns):
        run = np.flatnonzero((t >= waypoint_time[s["from_waypoint"]]) & (t <= waypoint_time[s["to_waypoint"]])
                             & (spray == 1) & (speed < 0.95 * job.task.speed))
        if not len(run):
            continue
        ax.plot(*spot[run].T, ".", color="darkorange", markersize=3, label="spot slowed by a joint limit" if k == 0 else None)
        slowest = run[np.nanargmin(speed[run])]
        ax.text(*spot[slowest], f"{100 * s['speed']:.1f} cm/s: {s['limit']}, {s['reason']}", fontsize=6, color="darkorange")


def _mark_collision(ax, result, poses: np.ndarray) -> None:
    """A red cross where the plan collides: the TCP at the colliding waypoint, or the cell Stage B names."""
    hit = result.collision
    if hit is None or result.feasible:
        return
    if hit["waypoint"] >= 0 and hit["waypoint"] < len(poses):
        at = poses[hit["waypoint"], :3, 3]
    else:
        at = np.asarray(result.cell_points)[hit["cell"]]
    a, b = hit["bodies"]
    ax.scatter(*at, color="red", marker="X", s=120, label=f"collision: {a} / {b} ({hit['distance'] * 1000:.1f} mm)")


def _equal_axes(ax, points: np.ndarray) -> None:
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 0.05) * 1.05
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))


def save_uv_grid(path: os.PathLike, job, result) -> None:
    plot_uv_grid(job, result).savefig(path, metadata={"Software": None})


def save_path(path: os.PathLike, job, mesh, result) -> None:
    plot_path(job, mesh, result).savefig(path, metadata={"Software": None})


def _seam_free_faces(uv: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Faces whose three uv corners are known and that do not straddle a seam of the flattening
    (an SoR wrap): no uv edge longer than ten times the median."""
    corners = uv[faces]
    known = np.isfinite(corners).all(axis=(1, 2))
    edges = np.linalg.norm(corners - np.roll(corners, 1, axis=1), axis=2).max(axis=1)
    limit = 10 * np.median(edges[known]) if known.any() else 0.0
    return known & (edges <= limit)


def plot_coat(job, mesh, result) -> Figure:
    """The simulated film thickness: on the flattened uv domain (left; faces left out of the
    statistics, the band along the boundary, shaded) and in 3D (right), one colour bar."""
    from matplotlib.colors import Normalize
    from matplotlib.tri import Triangulation
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    thickness = np.asarray(result.coat_thickness, dtype=float)
    counted = np.asarray(result.coat_counted, dtype=bool)
    faces = np.asarray(mesh.faces)
    stats = result.coat
    top = max(float(np.percentile(thickness[counted], 99.5)) if counted.any() else float(thickness.max()), 1e-12)
    norm = Normalize(vmin=0.0, vmax=top)
    fig = Figure(figsize=(13, 6), dpi=110, layout="constrained")

    ax = fig.add_subplot(1, 2, 1)
    uv = np.asarray(result.vertex_uv, dtype=float)
    keep = _seam_free_faces(uv, faces)
    if keep.any():
        tri = Triangulation(np.nan_to_num(uv[:, 0]), np.nan_to_num(uv[:, 1]), faces[keep])
        ax.tripcolor(tri, thickness, cmap="viridis", norm=norm, shading="gouraud")
        outside = ~counted[faces[keep]].all(axis=1)
        if outside.any():
            ax.tripcolor(Triangulation(tri.x, tri.y, faces[keep][outside]), np.zeros(outside.sum()),
                         cmap="Greys", vmin=0, vmax=1, alpha=0.35, shading="flat")
    for polygon in result.uv_boundary:
        loop = np.vstack([polygon, polygon[:1]])
        ax.plot(loop[:, 0], loop[:, 1], color="black", linewidth=0.8)
    ax.set_xlabel("u [m]")
    ax.set_ylabel("v [m]")
    ax.set_aspect("equal")
    ax.set_title(f"uv domain (shaded: band of {job.spray.width / 2 * 1000:.0f} mm left out of the figures)", fontsize=9)

    ax3 = fig.add_subplot(1, 2, 2, projection="3d")
    pose = job.mesh.pose.matrix()
    vertices = np.asarray(mesh.vertices) @ pose[:3, :3].T + pose[:3, 3]
    from matplotlib import colormaps

    colours = colormaps["viridis"](norm(thickness[faces].mean(axis=1)))
    ax3.add_collection3d(Poly3DCollection(vertices[faces], facecolors=colours, edgecolors="none"))
    _equal_axes(ax3, vertices)
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    ax3.view_init(elev=22, azim=-150)
    ax3.set_title("world frame", fontsize=9)
    from matplotlib.cm import ScalarMappable

    fig.colorbar(ScalarMappable(norm=norm, cmap="viridis"), ax=[ax, ax3], shrink=0.8, label="film thickness [um]")
    fig.suptitle(
        f"coat ({job.spray.profile}, {job.spray.width * 100:g} cm wide, flow {job.spray.flow:g} um m^2/s): "
        f"mean {stats['mean_um']:.1f} um, CV {stats['cv'] * 100:.1f} %, "
        f"{stats['within_10pct'] * 100:.0f} % of the area within +-10 %", fontsize=10)
    return fig


def save_coat(path: os.PathLike, job, mesh, result) -> None:
    plot_coat(job, mesh, result).savefig(path, metadata={"Software": None})
