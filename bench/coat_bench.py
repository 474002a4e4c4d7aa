"""Coat simulation: its speed (the vase's planned trajectory, a 100k-face plate) and the coat it
predicts (share of area within +-10 % of the mean) on the bundled jobs, on the corpus cases that plan
and on generated surfaces, each at the job's own spacing and at the one derived from the spray.

    .venv/bin/python bench/coat_bench.py [--quick] [--no-corpus]   # results: bench/results/coat.md (by hand)
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import freecover_cpp as fc
from freecover_cpp import _core
from freecover_cpp.examples import EXAMPLES
from freecover_cpp.job import load_job


def tcp_poses(config, result):
    q = np.asarray(result.traj_q)
    tool = np.asarray(config.tool)
    return [np.asarray(config.robot.fk(row)) @ tool for row in q]


def plan(job_path: Path, derived: bool = False):
    """Plans the job; with `derived`, without its task.pattern.spacing (the spacing follows from the spray)."""
    if derived:
        job_path = without_spacing(job_path)
    job = load_job(job_path)
    mesh = fc.load_mesh(job.mesh.file, units=job.mesh.units)
    config = job.to_config(mesh)
    return job, mesh, config, _core.Planner(config).plan(mesh)


def without_spacing(job_path: Path) -> Path:
    """A copy of the job (in a temporary folder, its mesh by absolute path) without task.pattern.spacing."""
    import yaml

    data = yaml.safe_load(job_path.read_text())
    data["task"].get("pattern", {}).pop("spacing", None)
    data["mesh"]["file"] = str((job_path.parent / data["mesh"]["file"]).resolve())
    out = Path(tempfile.mkdtemp(prefix="coat_bench_")) / job_path.name
    out.write_text(yaml.safe_dump(data, sort_keys=False))
    return out


def world_mesh(job, mesh):
    pose = job.mesh.pose.matrix()
    return fc.Mesh(np.asarray(mesh.vertices) @ pose[:3, :3].T + pose[:3, 3], mesh.faces)


def median_time(body, repeats: int) -> tuple[float, float]:
    """Median wall and CPU (this process) time of body(), s: on a loaded machine the CPU time is the figure."""
    wall, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        body()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return statistics.median(wall), statistics.median(cpu)


def ideal_coat(job, mesh, result) -> dict:
    """The coat of the same waypoint poses flown at exactly task.speed (TCP chord, poses slerped
    between waypoints, 1 mm samples), spraying only between waypoints of the same pass: what the
    plan would lay with an ideal timer and a spray mask."""
    from scipy.spatial.transform import Rotation, Slerp

    poses, passes = np.asarray(result.poses), np.asarray(result.wp_pass)
    tcp, times, mask, t = [], [], [], 0.0
    for i in range(len(poses) - 1):
        a, b = poses[i], poses[i + 1]
        length = float(np.linalg.norm(b[:3, 3] - a[:3, 3]))
        n = max(1, int(math.ceil(length / 0.001)))
        slerp = Slerp([0, 1], Rotation.from_matrix([a[:3, :3], b[:3, :3]]))
        for k in range(n):
            f = k / n
            pose = np.eye(4)
            pose[:3, :3] = slerp([f]).as_matrix()[0]
            pose[:3, 3] = (1 - f) * a[:3, 3] + f * b[:3, 3]
            tcp.append(pose)
            times.append(t + f * length / job.task.speed)
            mask.append(1 if passes[i] == passes[i + 1] else 0)
        t += length / job.task.speed
    thickness = _core.simulate_coat(world_mesh(job, mesh), tcp, times, job.spray.options(), job.task.offset,
                                    result.normal_sign, mask, points=np.asarray(result.cell_points),
                                    normals=np.asarray(result.cell_normals))
    area = np.full(len(thickness), result.du * result.dv)
    return _core.coat_statistics(thickness, area, list(np.asarray(result.coat_cell_counted, dtype=int)))


def row(name, job, mesh, result) -> str:
    if not result.feasible:
        return f"| {name} | infeasible ({result.failed_stage}) | | | | | | |"
    c, ideal = result.coat, ideal_coat(job, mesh, result)
    return (f"| {name} | {job.task.pattern.spacing * 1000:.0f} mm | {c['mean_um']:.1f} | {c['cv'] * 100:.1f} % | "
            f"{c['min_um']:.1f} / {c['max_um']:.1f} | **{c['within_10pct'] * 100:.0f} %** | "
            f"{ideal['within_10pct'] * 100:.0f} % (CV {ideal['cv'] * 100:.1f} %) | "
            f"{result.timings_s.get('coat', float('nan')) * 1000:.0f} ms |")


def plate(width: float, height: float, step: float, noise: float, seed: int) -> fc.Mesh:
    """A plate in the mesh xz-plane (winding normal -y), inner vertices jittered by noise * step, random diagonals."""
    rng = np.random.default_rng(seed)
    xs, zs = np.arange(0, width + 1e-9, step), np.arange(0, height + 1e-9, step)
    x, z = np.meshgrid(xs, zs)
    inner = (x > 0) & (x < width - 1e-9) & (z > 0) & (z < height - 1e-9)
    x = x + inner * rng.uniform(-noise, noise, x.shape) * step
    z = z + inner * rng.uniform(-noise, noise, z.shape) * step
    vertices = np.column_stack([x.ravel(), np.zeros(x.size), z.ravel()])
    idx = np.arange(x.size).reshape(x.shape)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    flip = rng.random(a.size) < 0.5
    t1 = np.where(flip[:, None], np.column_stack([a, b, c]), np.column_stack([a, b, d]))
    t2 = np.where(flip[:, None], np.column_stack([a, c, d]), np.column_stack([b, c, d]))
    return fc.Mesh(vertices, np.vstack([t1, t2]))


def cylinder(radius: float, height: float, arc_deg: float, step: float) -> fc.Mesh:
    phi = np.linspace(0, math.radians(arc_deg), max(3, int(math.radians(arc_deg) * radius / step)))
    zs = np.arange(0, height + 1e-9, step)
    p, z = np.meshgrid(phi, zs)
    vertices = np.column_stack([radius * np.cos(p).ravel(), radius * np.sin(p).ravel(), z.ravel()])
    idx = np.arange(p.size).reshape(p.shape)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    return fc.Mesh(vertices, np.vstack([np.column_stack([a, b, c]), np.column_stack([a, c, d])]))


GENERATED = {
    # name: (mesh, job text: the surface and placement)
    "plate 30x24 cm flat, jittered": (
        lambda: plate(0.30, 0.24, 0.008, 0.3, 1),
        "surface: {type: SoT}\npath: {roll: minimal_change}\n"
        "mesh: {file: m.ply, units: m, pose: {xyz: [0.35, -0.12, 0.1], rpy_deg: [-90, 0, 0]}}\n"),
    "cylinder r 12 cm, 120 deg": (
        lambda: cylinder(0.12, 0.25, 120, 0.008),
        "surface: {type: SoR, frame: {xyz: [0, 0, 0], rpy_deg: [0, 0, 0]}, tool_side: normals}\n"
        "path: {roll: minimal_change}\n"
        "mesh: {file: m.ply, units: m, pose: {xyz: [0.68, 0.0, 0.2], rpy_deg: [0, 0, 120]}}\n"),
}


def generated_rows(spacings) -> list[str]:
    import trimesh

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, (make, text) in GENERATED.items():
            mesh = make()
            trimesh.Trimesh(mesh.vertices, mesh.faces, process=False).export(os.path.join(tmp, "m.ply"))
            for spacing in spacings:
                job_path = Path(tmp) / "job.yaml"
                spacing_line = "" if spacing is None else f"task: {{pattern: {{spacing: {spacing}}}}}\n"
                job_path.write_text(text + spacing_line)
                job, mesh, _, result = plan(job_path)
                rows.append(row(name, job, mesh, result))
    return rows


# The corpus cases that planned end to end in bench/results/corpus.md, and those a coverage failure stopped.
CORPUS_CASES = ("wavy_panel-irr-face_up", "bulged_panel-reg-face_up", "bulged_panel-reg-noise-yawed",
                "concave_trough-reg-upright", "concave_trough-irr-noise-face_up", "concave_trough-irr-yawed-mm",
                "cove_corner-reg-yawed", "cove_corner-reg-face_up-mm", "bent_channel-reg-noise-yawed",
                "half_bell-reg-upright", "cove_corner-irr-noise-upright", "bent_channel-irr-noise-face_up")


def corpus_rows() -> list[str]:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from corpus import cases

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in CORPUS_CASES:
            job_path = cases.write_case(cases.CASES_BY_NAME[name], Path(tmp) / name)
            for derived in (False, True):
                job, mesh, _, result = plan(job_path, derived)
                rows.append(row(name + (" (derived)" if derived else ""), job, mesh, result))
    return rows


def speed_rows(repeats: int) -> list[str]:
    rows = []
    job, mesh, config, result = plan(EXAMPLES[[e.name for e in EXAMPLES].index("vase")].job(1))
    if result.feasible:
        world = world_mesh(job, mesh)
        poses, t = tcp_poses(config, result), list(result.traj_time)
        spray = job.spray.options()
        s = median_time(lambda: _core.simulate_coat(world, poses, t, spray, config.task.offset, result.normal_sign),
                        repeats)
        rows.append(f"| vase (arr1), planned trajectory | {len(mesh.faces)} | {len(t)} | {s[1] * 1000:.0f} ms | {s[0] * 1000:.0f} ms |")
    # A 100k-face plate, 0.40 x 0.30 m, and a raster of 4,500 samples 1 mm apart at the standoff.
    big = plate(0.40, 0.30, 0.40 / 260, 0.3, 2)
    poses, t = [], []
    for k in range(10):
        y = 0.02 + 0.03 * k
        for i in range(450):
            x = i / 449 * 0.40 if k % 2 == 0 else (449 - i) / 449 * 0.40
            pose = np.eye(4)
            pose[:3, :3] = [[1, 0, 0], [0, 0, 1], [0, -1, 0]]  # z (spray) along +y onto the plate at y = 0
            pose[:3, 3] = [x, -0.10, y]
            poses.append(pose)
            t.append(len(t) * 0.01)
    spray = _core.SprayOptions()
    s = median_time(lambda: _core.simulate_coat(big, poses, t, spray, 0.10, 1), repeats)
    rows.append(f"| plate 40x30 cm (generated) | {len(big.faces)} | {len(t)} | {s[1] * 1000:.0f} ms | {s[0] * 1000:.0f} ms |")
    return rows


HEADER = ("| job | spacing | mean um | CV | min / max um | within +-10 % | ideal timing: within +-10 % | coat time |\n"
          "|---|---|---|---|---|---|---|---|")


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true", help="arrangement 1 only, fewer repeats")
    parser.add_argument("--no-corpus", action="store_true", help="leave out the corpus cases")
    args = parser.parse_args()
    print(f"# {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, load {os.getloadavg()[0]:.1f}, "
          f"{os.cpu_count()} cores, freecover {fc.__version__}")
    print("\n## Simulation time (median)\n\n| case | faces | samples | simulate_coat CPU | wall |\n|---|---|---|---|---|")
    for line in speed_rows(3 if args.quick else 7):
        print(line, flush=True)
    print("\n## Coat on the bundled jobs (default spray: gaussian, 6 cm, flow 1)\n")
    print(HEADER)
    for example in EXAMPLES:
        for arrangement in (1,) if args.quick else (1, 2, 3):
            for derived in (False, True):
                job, mesh, _, result = plan(example.job(arrangement), derived)
                name = f"{example.name}/arr{arrangement}" + (" (derived)" if derived else "")
                print(row(name, job, mesh, result), flush=True)
    if not args.no_corpus:
        print("\n## Coat on the corpus (the case's spacing, then the derived one)\n")
        print(HEADER)
        for line in corpus_rows():
            print(line, flush=True)
    print("\n## Coat on generated surfaces (spacing: the job's derived default, then 30 mm)\n")
    print(HEADER)
    for line in generated_rows([None, 0.03]):
        print(line, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
