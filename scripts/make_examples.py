#!/usr/bin/env python3
"""Generates the bundled examples: the paper's four surfaces (Section VII) with its face counts,
and a job for each of three spatial arrangements relative to a Panda at the origin (z up).

    python scripts/make_examples.py [--out DIR]      # default: python/freecover_cpp/examples_data

Deterministic: the same script writes the same bytes. Each mesh is written in its own format and
units (see freecover_cpp.examples.EXAMPLES) to exercise the mesh reader. How the face counts arise:

- curvy  (SoT,    68): a sine curve of 34 segments extruded upward in one row: 34 quads x 2.
- cone   (SoR,    32): a 120 deg sector of a frustum, 16 segments around, one row: 16 quads x 2.
- vase   (SoR,  3743): the front 150 deg of a vase, 40 rings of 49 points (48 segments) except the lip
                       ring, which has 48 points: 38 full strips x 96 + the lip strip 48 + 47 = 3743.
- corner (SoTR, 9200): an L-shaped wall, 92 segments along U (leg, quarter arc, leg) x 50 rows: x 2.

Every part is built with its working side toward -x of its own frame (the walls) or outward (the
sectors), and S_f is placed as INTERFACES.md says ("Where curve C_0 lies"): C_0 runs along one edge
of the part, with v = 0 at its end nearer the S_f origin (the bottom). The SoR sectors start at
phi = 0 in their own mesh frame, so the C_0 edge has y = 0 exactly even in float32 STL.

The mesh poses lay the parts down in front of the robot with the working side facing up (tilted
toward the robot for the wall and the cone), where a Panda reaches best: tool pointing down, like
its ready pose, the part at x 0.35-0.65 m, |y| < 0.2 m, surface height about 0.05-0.3 m. Standing
walls facing the robot would need the tool horizontal at shoulder height, where the wrist (joint 6
in [-0.0175, 3.75] rad) runs out of range. Arrangement 1 is that comfortable placement; 2 moves the
part 0.12 m farther and 0.10 m higher and tilts it 15 deg more toward the robot; 3 moves it 0.22 m
to the side and 0.12 m up, turns it 35 deg about the vertical and tilts it 20 deg (both about the
centre of its bounding box). The jobs name the working side (tool_side: normals, the winding
normals): "auto" judges it from the robot base, which lies below the parts, and would pick the
underside of the corner and the vase. They also keep the tool roll by least change (path.roll:
minimal_change): rolling with the travel direction turns the tool 90 deg at every raster turn,
which the wrist cannot follow between two waypoints (a joint_jump).
"""

from __future__ import annotations

import argparse
import math
import struct
import sys
from pathlib import Path

import numpy as np
from scipy.interpolate import PchipInterpolator

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))
from freecover_cpp.examples import ARRANGEMENTS, DATA_DIR, EXAMPLES  # noqa: E402


# --- mesh building -------------------------------------------------------------------------------


def grid_faces(rows: int, cols: int) -> np.ndarray:
    """Two triangles per quad of a (rows + 1) x (cols + 1) vertex grid stored row by row."""
    faces = []
    for r in range(rows):
        for c in range(cols):
            a, b = r * (cols + 1) + c, r * (cols + 1) + c + 1
            d, e = a + cols + 1, b + cols + 1
            faces += [(a, b, e), (a, e, d)]
    return np.array(faces, dtype=np.int64)


def strip_faces(ring_a: np.ndarray, t_a: np.ndarray, ring_b: np.ndarray, t_b: np.ndarray) -> np.ndarray:
    """Triangles between two open rings of vertex indices with different point counts, walking both
    by their arc parameter t in [0, 1]: (len(a) - 1) + (len(b) - 1) triangles."""
    faces, i, j = [], 0, 0
    while i < len(ring_a) - 1 or j < len(ring_b) - 1:
        advance_a = j == len(ring_b) - 1 or (i < len(ring_a) - 1 and t_a[i + 1] <= t_b[j + 1])
        if advance_a:
            faces.append((ring_a[i], ring_a[i + 1], ring_b[j]))
            i += 1
        else:
            faces.append((ring_a[i], ring_b[j + 1], ring_b[j]))
            j += 1
    return np.array(faces, dtype=np.int64)


def orient_toward(vertices: np.ndarray, faces: np.ndarray, direction) -> np.ndarray:
    """Faces wound so that the area-weighted mean normal points along `direction`."""
    tri = vertices[faces]
    mean_normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]).sum(axis=0)
    return faces if mean_normal @ np.asarray(direction, float) > 0 else faces[:, ::-1].copy()


def curvy():
    """A sine-profiled wall 0.4 m wide (y) and 0.3 m tall (z), metres; the crests run along z."""
    width, height, amplitude, wavelength, segments = 0.40, 0.30, 0.02, 0.25, 34
    y = np.linspace(-width / 2, width / 2, segments + 1)
    x = amplitude * np.sin(2 * math.pi * (y + width / 2) / wavelength)
    vertices = np.array([(xi, yi, z) for z in (0.0, height) for xi, yi in zip(x, y)])
    return vertices, orient_toward(vertices, grid_faces(1, segments), (-1, 0, 0))


def sector(radius, z, phi):
    """Vertices of rings (one per entry of radius/z) over the angles phi, row by row."""
    return np.array([(r * math.cos(p), r * math.sin(p), h) for r, h in zip(radius, z) for p in phi])


def cone():
    """A frustum sector in cm: radius 20 at the bottom, 10 at the top, 30 tall, phi 0..120 deg."""
    phi = np.radians(np.linspace(0.0, 120.0, 17))
    vertices = sector((20.0, 10.0), (0.0, 30.0), phi)
    return vertices, orient_toward(vertices, grid_faces(1, 16), (0.5, math.sqrt(3) / 2, 0))


def vase():
    """The front 150 deg (phi 0..150) of a vase 300 mm tall, mm; its lip ring has one point fewer."""
    # A gentle neck: its concave radius of curvature (about 0.16 m) stays above the 0.10 m standoff, so
    # the tool's offset points do not fold back on themselves there.
    profile = PchipInterpolator([0, 40, 100, 170, 230, 270, 300], [70, 90, 104, 100, 88, 82, 84])
    rings, points = 40, 49
    z = np.linspace(0.0, 300.0, rings)
    t_full, t_lip = np.linspace(0, 1, points), np.linspace(0, 1, points - 1)
    body = sector(profile(z[:-1]), z[:-1], np.radians(150 * t_full))
    lip = sector(profile(z[-1:]), z[-1:], np.radians(150 * t_lip))
    vertices = np.vstack([body, lip])
    faces = [grid_faces(rings - 2, points - 1)]
    last_body_ring = np.arange((rings - 2) * points, (rings - 1) * points)
    lip_ring = np.arange(len(body), len(vertices))
    faces.append(strip_faces(last_body_ring, t_full, lip_ring, t_lip))
    return vertices, orient_toward(vertices, np.vstack(faces), (math.cos(math.radians(75)), math.sin(math.radians(75)), 0))


def u_point(s: float, leg: float, radius: float):
    """Point and unit tangent of the corner's curve U at arc length s (mm)."""
    arc = math.pi / 2 * radius
    if s <= leg:
        return (0.0, -250.0 + s), (0.0, 1.0)
    if s <= leg + arc:
        theta = (s - leg) / radius
        return (radius * (math.cos(theta) - 1), radius * (math.sin(theta) - 1)), (-math.sin(theta), math.cos(theta))
    return (-radius - (s - leg - arc), 0.0), (-1.0, 0.0)


def corner():
    """An L-shaped wall in mm: U runs up the leg x = 0 from y = -250, round a quarter arc of radius 80,
    and out along y = 0 to x = -250; 300 tall, bulging up to 30 toward the inside of the L."""
    leg, radius, height, segments, rows = 170.0, 80.0, 300.0, 92, 50
    arc = math.pi / 2 * radius
    s = np.linspace(0.0, 2 * leg + arc, segments + 1)
    u_curve, tangent = np.array([u_point(si, leg, radius) for si in s]).transpose(1, 0, 2)
    inward = np.column_stack([-tangent[:, 1], tangent[:, 0]])  # z x tangent: toward the inside of the L
    vertices = []
    for z in np.linspace(0.0, height, rows + 1):
        bulge = 30.0 * math.sin(math.pi * z / height)
        xy = u_curve + bulge * inward
        vertices += [(x, y, z) for x, y in xy]
    vertices = np.array(vertices)
    return vertices, orient_toward(vertices, grid_faces(rows, segments), (-1, -1, 0))


# --- file writers (own, so the bytes are fixed) ----------------------------------------------------


def write_stl(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    tri = vertices[faces]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    with open(path, "wb") as f:
        f.write(b"freecover example mesh".ljust(80, b" "))
        f.write(struct.pack("<I", len(faces)))
        for n, t in zip(normals, tri):
            f.write(struct.pack("<12fH", *n, *t.ravel(), 0))


def write_obj(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    lines = ["# freecover example mesh"] + [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n", encoding="ascii")


def write_ply(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    header = [
        "ply", "format ascii 1.0", "comment freecover example mesh",
        f"element vertex {len(vertices)}", "property float x", "property float y", "property float z",
        f"element face {len(faces)}", "property list uchar int vertex_indices", "end_header",
    ]
    lines = header + [f"{x:.6f} {y:.6f} {z:.6f}" for x, y, z in vertices]
    lines += [f"3 {a} {b} {c}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n", encoding="ascii")


WRITERS = {".stl": write_stl, ".obj": write_obj, ".ply": write_ply}
BUILDERS = {"curvy": curvy, "cone": cone, "vase": vase, "corner": corner}

# S_f (in mesh units) and the mesh pose of each arrangement (xyz m, rpy deg) in the robot base frame.
FRAMES = {
    "curvy": {"xyz": [0, -0.2, 0], "rpy_deg": [0, 0, 0]},  # C_0 along the bottom edge, v = 0 at y = -0.2
    "cone": {"xyz": [0, 0, 0], "rpy_deg": [0, 0, 0]},  # axis = z, C_0 on the phi = 0 edge (y = 0 exactly)
    "vase": {"xyz": [0, 0, 0], "rpy_deg": [0, 0, 0]},  # axis = z, C_0 on the phi = 0 edge
    "corner": {"xyz": [0, -250, 0], "rpy_deg": [0, 0, 0]},  # p_0 at the start of U, +y along U
}
POSES = {  # (x, y, z, roll, pitch, yaw) per arrangement; see the module docstring
    # the wall laid back 60 deg, facing up and toward the robot
    "curvy": ([0.40, 0.0, 0.20, 0, 60, 0], [0.544, 0.0, 0.269, 0, 45, 0], [0.451, 0.165, 0.28, 0, 40, 35]),
    # the sector on its side, axis horizontal along -x (narrow end toward the robot), its middle up
    "cone": (
        [0.65, 0.0, 0.005, 90, -30, -90],
        [0.797, 0.0, 0.148, 107.19, -28.88, -98.5],
        [0.65, 0.325, 0.184, 112.8, -28.02, -66.17],
    ),
    # on its side, the axis horizontal along +x (mouth away from the robot), the front 150 deg up;
    # its foot at x = 0.39 m: at 0.42 m the IK reached 24 of the 752 cells near the neck's far edge
    # only with the tool tilted, which is not "comfortably inside" (arrangements 2 and 3 moved alike)
    "vase": (
        [0.39, 0.0, 0.096, 90, -15, 90],
        [0.462, 0.0, 0.159, 74.5, -14.48, 93.97],
        [0.372, 0.152, 0.169, 69.35, -14.08, 130.24],
    ),
    # the L on its back: the wall's height along -x, the inside of the L (the working side) facing up
    "corner": (
        [0.65, 0.0, 0.084, -90, 45, 90],
        [0.795, 0.0, 0.227, -110.75, 43.08, 75.49],
        [0.648, 0.324, 0.262, -117.24, 41.64, 106.12],
    ),
}


def flow(values) -> str:
    return "[" + ", ".join(f"{v:g}" for v in values) + "]"


def job_text(example, arrangement: int) -> str:
    pose, frame = POSES[example.name][arrangement - 1], FRAMES[example.name]
    return f"""# {example.description(arrangement)} ({ARRANGEMENTS[arrangement]}).
# Generated by scripts/make_examples.py; lengths in metres except mesh.units for the mesh and S_f.
mesh:
  file: {example.mesh_file}
  units: {example.units}
  pose: {{xyz: {flow(pose[:3])}, rpy_deg: {flow(pose[3:])}}}
surface:
  type: {example.surface_type}
  frame: {{xyz: {flow(frame["xyz"])}, rpy_deg: {flow(frame["rpy_deg"])}}}
  tool_side: normals
robot:
  model: panda
  tool: {{xyz: [0, 0, 0.10], rpy_deg: [0, 0, 0]}}
task:
  offset: 0.10
  max_angle_deg: 10
  cell: [0.01, 0.01]
  pattern: {{kind: raster, spacing: 0.03, direction_deg: auto}}
  speed: 0.10
path:
  roll: minimal_change
feasibility:
  step_deg: 0.5
  seed: 1
"""


def make_examples(out: Path) -> None:
    for example in EXAMPLES:
        folder = out / example.name
        folder.mkdir(parents=True, exist_ok=True)
        vertices, faces = BUILDERS[example.name]()
        if len(faces) != example.faces:
            raise RuntimeError(f"{example.name}: built {len(faces)} faces, the paper's mesh has {example.faces}")
        mesh_path = folder / example.mesh_file
        WRITERS[mesh_path.suffix](mesh_path, vertices, faces)
        for arrangement in ARRANGEMENTS:
            (folder / f"arr{arrangement}.yaml").write_text(job_text(example, arrangement), encoding="utf-8")
        (folder / "job.yaml").write_text(job_text(example, 1), encoding="utf-8")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=DATA_DIR, help="output folder (default: %(default)s)")
    make_examples(parser.parse_args().out)


if __name__ == "__main__":
    main()
