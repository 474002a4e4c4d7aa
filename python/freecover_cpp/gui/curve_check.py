"""Does curve C_0 look right? The paper's Fig. 4(b)/(c): a misplaced S_f gives a curve that is too
short or only one piece of a broken section."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import trimesh

# C_0 shorter than this fraction of the part's extent in the section plane looks like Fig. 4(b): for a
# well-placed S_f the curve spans the part (a generatrix of an SoR is at least as long as the part is tall).
SHORT_FRACTION = 0.5
# C_0 is one piece of the section; when the pieces together are clearly longer, the section is broken.
BROKEN_FRACTION = 0.9


@dataclass
class CurveDiagnosis:
    """Curve C_0 (mesh frame, m), its length (m) and the warnings a user should see."""

    points: np.ndarray
    length: float
    section_length: float  # all pieces of the mesh's section by the same (half-)plane, m
    warnings: list[str] = field(default_factory=list)


def polyline_length(points: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum()) if len(points) > 1 else 0.0


def section_plane(surface_type: str, frame: np.ndarray) -> tuple[np.ndarray, bool, str]:
    """The plane that contains C_0 (INTERFACES.md): its normal (mesh frame), whether only the half
    with x_Sf >= 0 counts, and its name for messages."""
    x, y, z = frame[:3, 0], frame[:3, 1], frame[:3, 2]
    if surface_type == "SoT":
        return z, False, "xy-plane of S_f"
    if surface_type == "SoR":
        return y, True, "half-plane of S_f through z containing +x"
    if surface_type == "SoTR":
        return y, False, "xz-plane of S_f"
    raise ValueError(f"surface type must be SoT, SoR or SoTR, got {surface_type!r}")


def diagnose_c0(mesh: trimesh.Trimesh, surface_type: str, frame: np.ndarray, points: np.ndarray) -> CurveDiagnosis:
    """Checks C_0 (`points`, (K,3), mesh frame, m) of `surface_type` for the S_f pose `frame` (4x4, mesh frame)."""
    frame = np.asarray(frame, dtype=float)
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    normal, half, plane_name = section_plane(surface_type, frame)
    origin, x_axis = frame[:3, 3], frame[:3, 0]
    segments = trimesh.intersections.mesh_plane(mesh, normal, origin)
    if half and len(segments):
        segments = segments[((segments - origin) @ x_axis).min(axis=1) >= -1e-9]
    section_length = float(np.linalg.norm(segments[:, 1] - segments[:, 0], axis=1).sum()) if len(segments) else 0.0
    length = polyline_length(points)
    result = CurveDiagnosis(points=points, length=length, section_length=section_length)

    if len(points) < 2:
        result.warnings.append(f"curve C_0 is empty: the {plane_name} misses the mesh; move S_f onto the part")
        return result
    extent = _extent_in_plane(np.asarray(mesh.vertices), origin, normal, x_axis if half else None)
    if length < SHORT_FRACTION * extent:
        result.warnings.append(
            f"curve C_0 looks too short: {length * 1000:.0f} mm, while the part spans "
            f"{extent * 1000:.0f} mm in the {plane_name}; align the z axis of S_f with the axis A")
    if length < BROKEN_FRACTION * section_length:
        result.warnings.append(
            f"curve C_0 looks broken: it is {100 * length / section_length:.0f}% of the section by the {plane_name} "
            "(the section falls into pieces); move S_f where the part is one surface")
    return result


def _extent_in_plane(vertices: np.ndarray, origin: np.ndarray, normal: np.ndarray,
                     half_axis: np.ndarray | None) -> float:
    """Diagonal of the bounding box of the vertices projected into the plane (only those with
    (v - origin) . half_axis >= 0 when a half-plane is meant), m."""
    rel = vertices - origin
    if half_axis is not None:
        rel = rel[rel @ half_axis >= 0]
    if len(rel) == 0:
        return 0.0
    projected = rel - np.outer(rel @ normal, normal)
    return float(np.linalg.norm(projected.max(axis=0) - projected.min(axis=0)))
