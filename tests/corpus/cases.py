"""The corpus: named cases (shape x triangulation x noise x placement x units) and their job files.

    from corpus import cases
    job_yaml = cases.write_case(cases.CASES_BY_NAME["wavy_panel-reg-upright"], tmp_dir)

Every job uses the defaults a user would start from (offset 0.10 m, alpha 10 deg, the default tool
0.10 m along the flange z, the ready pose as start) with coarse cells so a case plans in seconds, and
only keys python/freecover_cpp/job.py accepts. The faces are wound toward the working side, so the
jobs say tool_side: normals; path.roll is minimal_change, as in the bundled jobs (rolling with the
travel direction turns the tool 90 deg at every raster turn).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List

import numpy as np
import yaml

from . import placements, shapes

NOISE = 0.0003  # m, sigma of the scan-like noise along the vertex normals


@dataclass(frozen=True)
class Case:
    shape: str  # a key of shapes.FAMILIES
    irregular: bool = False
    noisy: bool = False
    placement: str = "upright"  # a key of placements.PLACEMENTS
    units: str = "m"  # m | mm: the units the mesh file and S_f are written in
    cell: float = 0.02  # m, du = dv
    spacing: float = 0.04  # m, raster pass spacing
    fmt: str = "ply"  # ply | stl
    seed: int = 0

    @property
    def name(self) -> str:
        parts = [self.shape, "irr" if self.irregular else "reg"]
        if self.noisy:
            parts.append("noise")
        parts.append(self.placement)
        if self.units != "m":
            parts.append(self.units)
        return "-".join(parts)

    @property
    def surface_type(self) -> str:
        return shapes.FAMILIES[self.shape].surface_type

    def make_shape(self) -> shapes.Shape:
        tri = shapes.IRREGULAR if self.irregular else shapes.REGULAR
        return shapes.make_shape(self.shape, tri, NOISE if self.noisy else 0.0, seed=self.seed)


C = Case
CASES: List[Case] = [
    # SoT
    C("wavy_panel", placement="upright"),
    C("wavy_panel", irregular=True, placement="face_up", fmt="stl", seed=1),
    C("wavy_panel", noisy=True, placement="upright", units="mm", seed=2),
    C("wavy_panel", irregular=True, noisy=True, placement="edge", seed=3),
    C("bulged_panel", placement="face_up", fmt="stl"),
    C("bulged_panel", irregular=True, placement="upright_side", seed=4),
    C("bulged_panel", noisy=True, placement="yawed", seed=5),
    C("concave_trough", placement="upright", cell=0.015, spacing=0.03),
    C("concave_trough", irregular=True, noisy=True, placement="face_up", seed=6),
    C("concave_trough", irregular=True, placement="yawed", units="mm", fmt="stl", seed=7),
    # SoR
    C("half_bell", placement="upright"),
    C("half_bell", irregular=True, placement="face_up", seed=8),
    C("half_bell", noisy=True, placement="upright", seed=9),
    C("half_bell", irregular=True, noisy=True, placement="yawed", fmt="stl", seed=10),
    C("vase_segment", placement="upright", cell=0.015, spacing=0.03),
    C("vase_segment", irregular=True, noisy=True, placement="face_up", units="mm", seed=11),
    C("vase_segment", placement="edge", fmt="stl"),
    C("cone_segment", placement="face_up"),
    C("cone_segment", irregular=True, placement="upright_side", seed=12),
    C("cone_segment", irregular=True, noisy=True, placement="yawed", seed=13),
    # SoTR
    C("cove_corner", placement="yawed"),
    C("cove_corner", irregular=True, noisy=True, placement="upright", seed=14),
    C("cove_corner", placement="face_up", units="mm", fmt="stl"),
    C("cove_corner", irregular=True, placement="edge", seed=15),
    C("bent_channel", placement="upright"),
    C("bent_channel", irregular=True, noisy=True, placement="face_up", seed=16),
    C("bent_channel", noisy=True, placement="yawed", fmt="stl", seed=17),
]
CASES_BY_NAME: Dict[str, Case] = {c.name: c for c in CASES}
assert len(CASES_BY_NAME) == len(CASES), "case names must be unique"


def with_cell(case: Case, cell: float, spacing: float) -> Case:
    """The same case with other cell and pass sizes (the fast test subset uses coarser cells)."""
    return dataclasses.replace(case, cell=cell, spacing=spacing)


def random_cases(n: int, seed: int) -> List[Case]:
    """`n` cases drawn at random, for judging on surfaces the named cases do not hold: a shape family, a
    triangulation, noise (40 %), units (mm 20 %) and one of PLACEMENTS with its centre moved by up to 5 cm
    per axis and turned by up to 25 deg about the vertical; case seeds 1000 * seed + i, which CASES do not
    use. The placements are added to placements.PLACEMENTS as "BASE~SEED.I" (a process that runs the cases
    calls this first)."""
    rng = np.random.default_rng(seed)
    families, bases = sorted(shapes.FAMILIES), sorted(p for p in placements.PLACEMENTS if "~" not in p)
    out = []
    for i in range(n):
        base = placements.PLACEMENTS[bases[rng.integers(len(bases))]]
        centre = tuple(float(c + d) for c, d in zip(base.centre, rng.uniform(-0.05, 0.05, 3)))
        name = f"{base.name}~{seed}.{i}"
        placements.PLACEMENTS[name] = dataclasses.replace(base, name=name, centre=centre,
                                                          yaw_deg=base.yaw_deg + float(rng.uniform(-25, 25)))
        out.append(Case(families[rng.integers(len(families))], irregular=bool(rng.random() < 0.5),
                        noisy=bool(rng.random() < 0.4), placement=name,
                        units="mm" if rng.random() < 0.2 else "m", seed=1000 * seed + i))
    return out


def job_data(case: Case, mesh_file: str) -> dict:
    """job.yaml's content for `case`, its mesh in `mesh_file` (relative to the job)."""
    shape = case.make_shape()
    xyz, rpy = placements.pose_of(shape, placements.PLACEMENTS[case.placement])
    scale = 1000.0 if case.units == "mm" else 1.0
    frame_rpy = placements.rpy_deg(shape.frame[:3, :3])
    return {
        "mesh": {"file": mesh_file, "units": case.units,
                 "pose": {"xyz": [round(x, 6) for x in xyz], "rpy_deg": [round(a, 6) for a in rpy]}},
        "surface": {"type": case.surface_type,
                    "frame": {"xyz": [float(x) * scale for x in shape.frame[:3, 3]], "rpy_deg": list(frame_rpy)},
                    "tool_side": "normals"},
        "robot": {"model": "panda", "tool": {"xyz": [0, 0, 0.10], "rpy_deg": [0, 0, 0]}},
        "task": {"offset": 0.10, "max_angle_deg": 10, "cell": [case.cell, case.cell],
                 "pattern": {"kind": "raster", "spacing": case.spacing, "direction_deg": "auto"}, "speed": 0.10},
        "feasibility": {"step_deg": 0.5, "seed": 1},
        "path": {"roll": "minimal_change"},
        "output": "out",
    }


def write_case(case: Case, directory) -> Path:
    """Writes the case's mesh and job.yaml into `directory` (created); returns the job.yaml path.
    The pose written is rounded to 1e-6 m / deg; world_mesh() uses the same rounded pose."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    shape = case.make_shape()
    mesh_file = f"{case.name}.{case.fmt}"
    vertices = shape.vertices * (1000.0 if case.units == "mm" else 1.0)
    writer = shapes.write_ply if case.fmt == "ply" else shapes.write_stl
    writer(directory / mesh_file, vertices, shape.faces)
    data = job_data(case, mesh_file)
    job = directory / "job.yaml"
    text = f"# corpus case {case.name}: {case.surface_type} {case.shape}, written by tests/corpus/cases.py\n"
    job.write_text(text + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=110), encoding="utf-8")
    return job


def world_mesh(case: Case):
    """(vertices in the base frame, m; faces) of the case as its job places it."""
    shape = case.make_shape()
    pose = job_data(case, "-")["mesh"]["pose"]
    r = placements.rotation_from_rpy(pose["rpy_deg"])
    return shape.vertices @ r.T + np.asarray(pose["xyz"]), shape.faces
