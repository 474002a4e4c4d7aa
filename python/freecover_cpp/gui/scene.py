"""The 3D scene: robot base frame, the part in its arrangement, S_f, curve C_0, uv-cells, pattern and TCP path.

Scene tree: /base (world = robot base), /mesh (the part's frame, posed in world) with its children
/mesh/part, /mesh/S_f, /mesh/c0, /mesh/grid in mesh coordinates, and /results/* in world coordinates.
"""

from __future__ import annotations

from typing import Optional

import numpy as np
import viser
from matplotlib.colors import to_rgb

from .. import report
from .robot_view import wxyz_of

PART_COLOR = (170, 185, 205)
CURVE_COLOR = (250, 210, 0)          # the paper's yellow C_0
GRID_COLOR = (31, 119, 180)          # Fig. 10's blue cells
PATTERN_COLOR = (220, 30, 30)        # the pattern in red
TCP_PATH_COLOR = (20, 160, 90)
SPOT_ON_SPEED, SPOT_SLOW, SPOT_FAST, SPOT_OFF = (40, 180, 60), (40, 90, 230), (230, 40, 40), (150, 150, 150)
# The component colours of run's uv_grid.png, so the page and the report figures agree.
UNREACHED_COLOR = tuple(int(255 * c) for c in to_rgb(report.UNREACHED_COLOUR))
COMPONENT_COLORS = np.array([[int(255 * c) for c in to_rgb(h)] for h in report.COMPONENT_COLOURS], dtype=np.uint8)
# Cell status (PlanResult.cell_status, to_string(CellStatus) in feasibility_checker.cpp) -> colour
# for the reachability view.
STATUS_COLORS = {
    "start": (255, 255, 255),
    "connected": (40, 180, 70),
    "unreached": (150, 150, 150),
    "no_ik": (220, 40, 40),
    "exhausted": (240, 140, 20),
    "budget_reached": (150, 60, 200),
}


def component_colors(component: np.ndarray) -> np.ndarray:
    """(n,3) uint8 colours of cells by connected component (-1 = unreached, grey)."""
    component = np.asarray(component, dtype=int)
    colors = COMPONENT_COLORS[np.maximum(component, 0) % len(COMPONENT_COLORS)].copy()
    colors[component < 0] = UNREACHED_COLOR
    return colors


def status_colors(status: list[str]) -> np.ndarray:
    """(n,3) uint8 colours of cells by feasibility status (reachability)."""
    return np.array([STATUS_COLORS.get(s, UNREACHED_COLOR) for s in status], dtype=np.uint8).reshape(-1, 3)


def spot_speed_colors(spot: np.ndarray, speed: np.ndarray, spray: np.ndarray, target: float):
    """The samples whose spot hits the part and their colours (see Scene.show_spot_speed)."""
    spot, speed, spray = np.asarray(spot, dtype=float), np.asarray(speed, dtype=float), np.asarray(spray)
    hit = np.isfinite(spot).all(axis=1) & np.isfinite(speed)
    ratio = speed[hit] / target
    colors = np.tile(np.array([SPOT_ON_SPEED], dtype=np.uint8), (int(hit.sum()), 1))
    colors[ratio < 0.95] = SPOT_SLOW
    colors[ratio > 1.05] = SPOT_FAST
    colors[spray[hit] == 0] = SPOT_OFF
    return spot[hit], colors


def polyline_segments(points: np.ndarray) -> np.ndarray:
    """(K,3) polyline -> (K-1, 2, 3) segments for add_line_segments."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    return np.stack([points[:-1], points[1:]], axis=1)


class SceneView:
    """Owns every scene node except the robot. `size` (m) is the part's diagonal, which scales markers."""

    def __init__(self, scene: viser.SceneApi, vertices: np.ndarray, faces: np.ndarray, mesh_pose: np.ndarray):
        self._scene = scene
        self.size = float(np.linalg.norm(np.ptp(vertices, axis=0))) or 1.0
        scene.add_frame("/base", axes_length=0.2, axes_radius=0.006)
        scene.add_label("/base/label", "robot base", position=(0.0, 0.0, -0.04))
        scene.add_grid("/floor", width=2.0, height=2.0, cell_size=0.1, position=(0.0, 0.0, -0.001))
        self._mesh_root = scene.add_frame("/mesh", show_axes=False)
        self._part = scene.add_mesh_simple("/mesh/part", vertices, faces, color=PART_COLOR, side="double", opacity=0.85)
        self._vertices, self._faces = np.asarray(vertices, dtype=float), np.asarray(faces)
        self._surface_frame = scene.add_frame("/mesh/S_f", axes_length=0.25 * self.size, axes_radius=0.006 * self.size)
        self.set_mesh_pose(mesh_pose)

    def frame_camera(self, camera: viser.InitialCameraConfig, vertices: np.ndarray, mesh_pose: np.ndarray) -> None:
        """Points the first view at the robot and the part together, from the front left and above."""
        part_centre = mesh_pose[:3, :3] @ vertices.mean(axis=0) + mesh_pose[:3, 3]
        look_at = 0.5 * (part_centre + np.array([0.0, 0.0, 0.4]))  # 0.4 m: about the Panda's shoulder
        reach = max(1.0, float(np.linalg.norm(part_centre[:2])) + self.size)
        camera.up = (0.0, 0.0, 1.0)
        camera.look_at = look_at
        camera.position = look_at + reach * np.array([0.65, -1.0, 0.6])

    def set_mesh_pose(self, pose: np.ndarray) -> None:
        """The part's arrangement: mesh frame in world, 4x4."""
        self._mesh_root.position = pose[:3, 3]
        self._mesh_root.wxyz = wxyz_of(pose)

    def set_surface_frame(self, frame: np.ndarray) -> None:
        """S_f in the mesh frame, 4x4, metres."""
        self._surface_frame.position = frame[:3, 3]
        self._surface_frame.wxyz = wxyz_of(frame)

    def _lines(self, name: str, points: Optional[np.ndarray], color: tuple[int, int, int], thickness: float) -> None:
        if points is None or len(points) < 2:
            self._scene.remove_by_name(name)
            return
        self._scene.add_line_segments(name, polyline_segments(points), color, thickness=thickness * self.size)

    def _points(self, name: str, points: Optional[np.ndarray], colors, size: float) -> None:
        if points is None or len(points) == 0:
            self._scene.remove_by_name(name)
            return
        self._scene.add_point_cloud(name, np.asarray(points, dtype=np.float32), colors, point_size=size,
                                    point_shape="circle", precision="float32")

    def show_curve(self, points: np.ndarray) -> None:
        """Curve C_0 (mesh frame) in yellow."""
        self._lines("/mesh/c0", points, CURVE_COLOR, 0.012)

    def show_grid(self, points: Optional[np.ndarray], cell_size: float) -> None:
        """Cell centres of a generated grid (mesh frame), before any feasibility colouring."""
        self._points("/mesh/grid", points, GRID_COLOR, 0.8 * cell_size)

    def show_cells(self, points: Optional[np.ndarray], colors: Optional[np.ndarray], cell_size: float) -> None:
        """Planned cells (world frame) coloured by component or reachability."""
        self._points("/results/cells", points, colors, 0.8 * cell_size)

    def show_pattern(self, points: Optional[np.ndarray], tcp: Optional[np.ndarray] = None, cell_size: float = 0.0) -> None:
        """The coverage pattern H on the surface (world frame) in red. With the TCP positions of its
        waypoints (world frame) it is drawn lifted by half a cell towards the tool, in front of the
        cell discs that would otherwise hide it."""
        if points is not None and tcp is not None and len(tcp) == len(points) and cell_size > 0:
            towards_tool = np.asarray(tcp, dtype=float) - points
            length = np.linalg.norm(towards_tool, axis=1, keepdims=True)
            points = points + 0.5 * cell_size * towards_tool / np.where(length > 0, length, 1.0)
        self._lines("/results/pattern", points, PATTERN_COLOR, 0.008)

    def show_spot_speed(self, spot: Optional[np.ndarray], speed: Optional[np.ndarray], spray: Optional[np.ndarray],
                        target: float, cell_size: float = 0.0) -> None:
        """The spray spot of the timed samples (world frame) coloured by its speed against the target
        (m/s): green within +-5 %, blue slower, red faster; grey where the gun is off."""
        if spot is None or speed is None or spray is None:
            self._points("/results/spot_speed", None, None, 0.0)
            return
        self._points("/results/spot_speed", *spot_speed_colors(spot, speed, spray, target), 0.25 * cell_size)

    def show_tcp_path(self, points: Optional[np.ndarray]) -> None:
        """The TCP positions of the planned poses (world frame)."""
        self._lines("/results/tcp_path", points, TCP_PATH_COLOR, 0.004)

    def show_coat(self, thickness: Optional[np.ndarray]) -> None:
        """The simulated film thickness per mesh vertex (micrometres) as vertex colours (viridis, 0 to
        the 99.5th percentile) in place of the grey part; None shows the grey part again."""
        if thickness is None or len(thickness) != len(self._vertices):
            self._scene.remove_by_name("/mesh/coat")
            self._part.visible = True
            return
        import trimesh
        from matplotlib import colormaps

        top = max(float(np.percentile(thickness, 99.5)), 1e-12)
        colours = (colormaps["viridis"](np.clip(thickness / top, 0.0, 1.0)) * 255).astype(np.uint8)
        coat = trimesh.Trimesh(self._vertices, self._faces, vertex_colors=colours, process=False)
        self._scene.add_mesh_trimesh("/mesh/coat", coat)
        self._part.visible = False
