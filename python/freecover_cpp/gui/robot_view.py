"""The arm in the 3D scene: capsules between consecutive joint-frame origins, and the tool."""

from __future__ import annotations

import numpy as np
import viser

LINK_COLOR = (235, 235, 240)
JOINT_COLOR = (90, 90, 100)
TOOL_COLOR = (230, 120, 30)


def rotation_z_to(direction: np.ndarray) -> np.ndarray:
    """Quaternion (w, x, y, z) of the shortest rotation taking +z onto the unit vector `direction`."""
    z = np.array([0.0, 0.0, 1.0])
    d = direction / np.linalg.norm(direction)
    cos = float(np.dot(z, d))
    if cos < -1.0 + 1e-12:  # opposite: any axis perpendicular to z does
        return np.array([0.0, 1.0, 0.0, 0.0])
    axis = np.cross(z, d)
    q = np.array([1.0 + cos, *axis])
    return q / np.linalg.norm(q)


def wxyz_of(transform: np.ndarray) -> np.ndarray:
    """Quaternion (w, x, y, z) of the rotation part of a 4x4 transform."""
    return viser.transforms.SO3.from_matrix(transform[:3, :3]).wxyz


class RobotView:
    """Draws a serial arm from `robot.joint_frames(q)` plus the TCP `tool` (4x4, tip frame) under `root`.

    The distance between consecutive joint origins is fixed by the links, so each capsule is created
    once and only moved by `show(q)`.
    """

    def __init__(self, scene: viser.SceneApi, robot, tool: np.ndarray, q: np.ndarray, root: str = "/robot",
                 radius: float = 0.035):
        self._scene = scene
        self._robot = robot
        self._tool = np.asarray(tool, dtype=float)
        origins = self._origins(q)
        # Coincident joint origins (the Panda's J1/J2, J6/J7 axes cross) give no capsule.
        self._links = [i for i in range(len(origins) - 1) if np.linalg.norm(origins[i + 1] - origins[i]) > 1e-6]
        self._link_nodes = [
            scene.add_cylinder(f"{root}/link{i}", radius=radius, height=float(np.linalg.norm(origins[i + 1] - origins[i])),
                               color=LINK_COLOR)
            for i in self._links
        ]
        self._joint_nodes = [scene.add_icosphere(f"{root}/joint{i}", radius=radius * 1.15, color=JOINT_COLOR)
                             for i in range(len(origins))]
        tool_length = float(np.linalg.norm(self._tool[:3, 3]))
        self._tool_node = (scene.add_cylinder(f"{root}/tool", radius=radius * 0.35, height=tool_length, color=TOOL_COLOR)
                           if tool_length > 1e-6 else None)
        self._tcp_node = scene.add_frame(f"{root}/tcp", axes_length=0.06, axes_radius=0.004)
        self.show(q)

    def _origins(self, q: np.ndarray) -> list[np.ndarray]:
        return [np.asarray(f)[:3, 3] for f in self._robot.joint_frames(np.asarray(q, dtype=float))]

    def show(self, q: np.ndarray) -> np.ndarray:
        """Moves the drawing to configuration q (rad); returns the TCP pose (4x4, base frame)."""
        frames = [np.asarray(f) for f in self._robot.joint_frames(np.asarray(q, dtype=float))]
        origins = [f[:3, 3] for f in frames]
        for node, i in zip(self._link_nodes, self._links):
            node.position = 0.5 * (origins[i] + origins[i + 1])
            node.wxyz = rotation_z_to(origins[i + 1] - origins[i])
        for node, origin in zip(self._joint_nodes, origins):
            node.position = origin
        tcp = frames[-1] @ self._tool
        if self._tool_node is not None:
            self._tool_node.position = 0.5 * (origins[-1] + tcp[:3, 3])
            self._tool_node.wxyz = rotation_z_to(tcp[:3, 3] - origins[-1])
        self._tcp_node.position = tcp[:3, 3]
        self._tcp_node.wxyz = wxyz_of(tcp)
        return tcp

    def remove(self) -> None:
        """Takes the arm out of the scene (before a new robot or tool is drawn)."""
        for node in [*self._link_nodes, *self._joint_nodes, self._tcp_node]:
            node.remove()
        if self._tool_node is not None:
            self._tool_node.remove()
