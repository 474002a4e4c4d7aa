"""The command line: ``python -m freecover_cpp run|check|gui|examples|suggest``.

Exit status: 0 planned; 3 planned but infeasible; 2 bad input (one line on stderr naming the file,
key or face at fault); 1 internal error (with a traceback); 130 interrupted.
"""

from __future__ import annotations

import argparse
import math
import signal
import sys
import threading
import traceback
import warnings
from pathlib import Path
from typing import List, Optional, TextIO

import numpy as np

from . import _core
from .examples import EXAMPLES, example_job
from .job import Job, load_job
from .outputs import check_target, write_outputs

EXIT_OK, EXIT_INTERNAL, EXIT_BAD_INPUT, EXIT_INFEASIBLE, EXIT_INTERRUPTED = 0, 1, 2, 3, 130
BAD_INPUT = (_core.InvalidInputError, _core.MeshError, _core.RobotModelError)


class ProgressBar:
    """The planner's progress on a stream: a bar redrawn in place on a terminal, one line per
    stage otherwise (logs, CI), nothing when disabled."""

    WIDTH = 30

    def __init__(self, stream: TextIO, enabled: bool = True):
        self.stream = stream
        self.enabled = enabled
        self.tty = stream.isatty()
        self.stage: Optional[str] = None
        self.percent = -1

    def __call__(self, stage: str, fraction: float) -> None:
        if not self.enabled:
            return
        if stage != self.stage:
            self.close()
            self.stage, self.percent = stage, -1
            if not self.tty:
                print(f"freecover: {stage} ...", file=self.stream, flush=True)
        percent = int(min(max(fraction, 0.0), 1.0) * 100)
        if self.tty and percent != self.percent:
            filled = self.WIDTH * percent // 100
            bar = "#" * filled + "." * (self.WIDTH - filled)
            self.stream.write(f"\r{stage:<12} [{bar}] {percent:3d}%")
            self.stream.flush()
        self.percent = percent

    def close(self) -> None:
        """Ends the current bar's line."""
        if self.enabled and self.tty and self.stage is not None:
            self.stream.write("\n")
            self.stream.flush()
        self.stage = None


def main(argv: Optional[List[str]] = None) -> int:
    args = _parser().parse_args(argv)
    try:
        return args.handler(args)
    except BAD_INPUT as exc:
        _error(" ".join(str(exc).split()))
        return EXIT_BAD_INPUT
    except (FileNotFoundError, IsADirectoryError) as exc:
        _error(f"{exc.filename}: {exc.strerror.lower()}")
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        _error("interrupted")
        return EXIT_INTERRUPTED
    except Exception:  # an internal error: the traceback is what a bug report needs
        traceback.print_exc()
        return EXIT_INTERNAL


def _error(message: str) -> None:
    print(f"freecover: error: {message}", file=sys.stderr)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m freecover_cpp", description="Robot coverage planning on 3D freeform surfaces.")
    parser.add_argument("--version", action="version", version=f"freecover {_core.__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    run = commands.add_parser("run", help="plan a job and write its outputs")
    _add_job_arguments(run)
    run.add_argument("--out", type=Path, help="output directory (default: the job's output, or ./out/NAME for --example)")
    run.add_argument("--force", action="store_true", help="replace an existing output directory")
    run.add_argument("--quiet", action="store_true", help="no progress and no summary")
    run.set_defaults(handler=_run)

    check = commands.add_parser("check", help="validate a job and its mesh, print what would run")
    _add_job_arguments(check)
    check.set_defaults(handler=_check)

    gui = commands.add_parser("gui", help="open the browser interface")
    gui.add_argument("job", nargs="?", type=Path, help="job.yaml to open")
    gui.add_argument("--example", metavar="NAME", help="open a bundled example instead")
    gui.add_argument("--port", type=int, default=8080)
    gui.set_defaults(handler=_gui)

    examples = commands.add_parser("examples", help="list the bundled example jobs")
    examples.set_defaults(handler=_examples)

    suggest = commands.add_parser("suggest", help="fit SoT, SoR and SoTR to a mesh and propose S_f")
    suggest.add_argument("mesh", type=Path, help="the mesh file")
    suggest.add_argument("--units", default="m", help="the mesh's units: m | cm | mm | in (default m)")
    suggest.add_argument("--write-job", type=Path, metavar="JOB.yaml", help="write a job.yaml with the best fit")
    suggest.set_defaults(handler=_suggest)
    _add_scale_out_commands(commands)
    return parser


def _add_job_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("job", nargs="?", type=Path, help="job.yaml")
    group.add_argument("--example", metavar="NAME", help="a bundled job: NAME or NAME/arrK (see `examples`)")


def _job_path(args) -> Path:
    return example_job(args.example) if args.example else args.job


def _prepare(job: Job):
    """The job's mesh (metres, mesh frame) and planner config. Mesh warnings are not shown here but
    kept in mesh.warnings, for each command to report once."""
    from .mesh_io import MeshWarning, load_mesh

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MeshWarning)
        mesh = load_mesh(job.mesh.file, units=job.mesh.units)
    return mesh, job.to_config(mesh)


def _load_job(args) -> Job:
    """The job of the command line, writing to --out, or ./out/NAME for an example."""
    job = load_job(_job_path(args))
    if getattr(args, "out", None) is not None:
        return job.with_output(args.out)
    if args.example:
        return job.with_output(Path("out") / args.example.replace("/", "_"))
    return job


def _run(args) -> int:
    job = _load_job(args)
    check_target(job.output, args.force)  # first, not after minutes of planning
    mesh, config = _prepare(job)
    for warning in mesh.warnings:
        print(f"freecover: warning: {job.mesh.file.name}: {warning}", file=sys.stderr)
    for warning in config.robot.limit_warnings:
        print(f"freecover: warning: {job.source}: robot.limits: {warning}", file=sys.stderr)
    for warning in job.warnings:
        print(f"freecover: warning: {warning}", file=sys.stderr)
    planner = _core.Planner(config)
    progress = ProgressBar(sys.stderr, enabled=not args.quiet)
    try:
        result = _plan(planner, mesh, progress)
    finally:
        progress.close()
    out = write_outputs(job.output, job, mesh, config.robot, result, force=args.force, config=config)
    if not args.quiet:
        _print_summary(result, out, job.task.speed)
    if not result.feasible:
        print(f"freecover: infeasible ({result.failed_stage}): {result.reason}", file=sys.stderr)
        return EXIT_INFEASIBLE
    return EXIT_OK


def _plan(planner, mesh, progress):
    """Runs the planner; Ctrl-C asks the C++ side to stop (its cancel hook), then raises KeyboardInterrupt."""
    interrupted = threading.Event()
    previous = signal.signal(signal.SIGINT, lambda signum, frame: interrupted.set())
    try:
        result = planner.plan(mesh, progress=progress, cancel=interrupted.is_set)
    finally:
        signal.signal(signal.SIGINT, previous)
    if interrupted.is_set():
        raise KeyboardInterrupt
    return result


def _print_summary(result, out: Path, speed: float) -> None:
    m = result.metrics
    print(f"cells: {len(result.cell_jk)} in {result.num_components} component(s)")
    if len(result.wp_cell):
        print(f"pattern: {len(result.wp_cell)} waypoints in {result.pattern_passes} passes, "
              f"direction {math.degrees(result.pattern_direction):.1f} deg")
    if result.feasible:
        print(f"path: {result.singularities_found} singularities found, {result.singularities_fixed} fixed; "
              f"max psi {m['max_psi_samples_deg']:.2f} deg on the painted samples "
              f"({m['max_psi_spray_off_deg']:.2f} with the spray off); {m['exec_time_min']:.2f} min")
        _print_spot_speed(result, speed)
    if len(result.coat_thickness):
        c = result.coat
        print(f"coat: mean {c['mean_um']:.1f} um, std {c['std_um']:.1f} um (CV {c['cv'] * 100:.0f} %), "
              f"min {c['min_um']:.1f} max {c['max_um']:.1f} um; {c['within_10pct'] * 100:.0f} % of the area "
              f"within +-10 % of the mean")
    print(f"outputs: {out}")


SLOWDOWNS_SHOWN = 5  # the slowest ones; the report lists every one


def _print_spot_speed(result, speed: float) -> None:
    """The spray spot's speed on the passes, and each slowdown a joint limit forces."""
    m = result.metrics
    print(f"spot speed: {100 * m['spot_within_5pct_on_pass']:.1f} % of the pass length on the part within +-5 % of "
          f"{100 * speed:.1f} cm/s; lowest {100 * m['spot_min_on_pass_m_s']:.1f} cm/s on a pass")
    slowest = sorted(result.slowdowns, key=lambda s: s["speed"])
    for s in slowest[:SLOWDOWNS_SHOWN]:
        print(f"  slowdown: waypoints {s['from_waypoint']}-{s['to_waypoint']} at {100 * s['speed']:.1f} cm/s "
              f"({s['limit']} limit; {s['reason']})")
    if len(slowest) > SLOWDOWNS_SHOWN:
        print(f"  and {len(slowest) - SLOWDOWNS_SHOWN} more slowdowns (report.json: path.spot_speed.slowdowns; "
              f"path.png marks them)")


def _check(args) -> int:
    job = _load_job(args)
    mesh, config = _prepare(job)
    problems = config.validate()
    if problems:
        raise _core.InvalidInputError(f"{job.source}: " + "; ".join(problems))
    for line in describe(job, mesh, config):
        print(line)
    return EXIT_OK


def describe(job: Job, mesh, config) -> List[str]:
    """What a run of the job would do, for `check`: the mesh, surface, robot, task and estimates."""
    vertices, faces = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    extent = vertices.max(axis=0) - vertices.min(axis=0)
    tri = vertices[faces]
    area = 0.5 * float(np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1).sum())
    pose = job.mesh.pose.matrix()
    world = vertices @ pose[:3, :3].T + pose[:3, 3]
    robot, task, pattern = config.robot, job.task, job.task.pattern
    du, dv = task.cell
    path_length = area / pattern.spacing
    direction = "auto" if pattern.direction_deg is None else f"{pattern.direction_deg:g} deg"
    lines = [
        f"job: {job.path}",
        f"mesh: {job.mesh.file.name} ({job.mesh.units}): {len(faces)} faces, {len(vertices)} vertices, "
        f"extent {extent[0]:.3f} x {extent[1]:.3f} x {extent[2]:.3f} m, area {area:.4f} m^2",
        f"placed: world bounding box {_fmt_vec(world.min(axis=0))} .. {_fmt_vec(world.max(axis=0))} m",
        f"surface: {job.surface.type}, S_f at {_fmt_vec(np.asarray(job.surface.frame.xyz) * job.mesh.scale)} m "
        f"rpy {_fmt_vec(job.surface.frame.rpy_deg)} deg (mesh frame), tool side {job.surface.tool_side}",
        f"robot: {robot.name}, {robot.dof} joints ({', '.join(robot.joint_names)}), "
        f"TCP at {_fmt_vec(job.robot.tool.xyz)} m from {robot.tip_link}",
        f"task: offset {task.offset:g} m, max angle {task.max_angle_deg:g} deg, cells {du:g} x {dv:g} m, "
        f"{pattern.kind} pattern spacing {pattern.spacing:g} m direction {direction}, speed {task.speed:g} m/s",
        f"estimate: about {area / (du * dv):.0f} cells, {path_length:.2f} m of pattern, "
        f"{path_length / task.speed / 60:.2f} min at the tool speed",
        f"output: {job.output}" + (" (exists: run needs --force)" if job.output.exists() else ""),
    ]
    lines += [f"warning: {w}" for w in mesh.warnings]
    lines += [f"warning: robot.limits: {w}" for w in robot.limit_warnings]
    lines += [f"warning: {w}" for w in job.warnings]
    return lines


def _fmt_vec(values) -> str:
    return "(" + ", ".join(f"{v:.3f}" for v in values) + ")"


def _gui(args) -> int:
    from . import gui

    job_path = example_job(args.example) if args.example else args.job
    gui.serve(str(job_path) if job_path is not None else None, args.port)
    return EXIT_OK


def _suggest(args) -> int:
    import os

    from .mesh_io import UNIT_SCALE, load_mesh
    from .suggest import describe as describe_fits, job_stub, suggest

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        mesh = load_mesh(args.mesh, units=args.units)
    for w in caught:
        print(f"freecover: warning: {w.message}", file=sys.stderr)
    fits = suggest(mesh)
    for line in describe_fits(fits, UNIT_SCALE[args.units]):
        print(line)
    if args.write_job is not None:
        if args.write_job.exists():
            raise _core.InvalidInputError(f"{args.write_job}: exists; not overwritten")
        relative = os.path.relpath(args.mesh.resolve(), args.write_job.resolve().parent)
        args.write_job.write_text(job_stub(fits[0], relative, args.units, UNIT_SCALE[args.units]))
        print(f"job: {args.write_job}")
    return EXIT_OK


def _examples(args) -> int:
    for example in EXAMPLES:
        print(f"{example.description(1)} (also {example.name}/arr2, {example.name}/arr3)")
    return EXIT_OK


# --- place and batch: many plans side by side (placement.py, batch.py) -------------------------


def _add_scale_out_commands(commands) -> None:
    place = commands.add_parser("place", help="search where to put the part so that the job plans end to end")
    _add_job_arguments(place)
    place.add_argument("--out", type=Path, help="output directory (default: the job's output + '_place')")
    batch = commands.add_parser("batch", help="plan (or place) many jobs, one output directory each")
    batch.add_argument("inputs", nargs="+", type=Path, metavar="JOB.yaml|DIR", help="job files, or directories of them")
    batch.add_argument("--out", type=Path, default=Path("out") / "batch", help="output directory (default: out/batch)")
    batch.add_argument("--place", action="store_true", help="search each job's placement instead of planning it as given")
    batch.add_argument("--max-jobs", type=int, metavar="N", help="stop after N jobs (rerun to go on)")
    place.add_argument("--max-candidates", type=int, metavar="N", help="stop after N candidates (rerun to go on)")
    for sub in (place, batch):
        sub.add_argument("--ray", metavar="auto|ADDRESS", help="run on a Ray cluster instead of the local cores")
        sub.add_argument("--workers", type=int, metavar="N", help="local threads (default: every core)")
        sub.add_argument("--force", action="store_true", help="replace an existing output directory")
        sub.add_argument("--quiet", action="store_true", help="no progress bar and no summary")
    place.set_defaults(handler=_place)
    batch.set_defaults(handler=_batch)


def _place(args) -> int:
    from . import placement

    job = load_job(_job_path(args))
    out = args.out if args.out is not None else job.output.with_name(
        (args.example.replace("/", "_") if args.example else job.output.name) + "_place")
    engine = placement.make_engine(args.ray, args.workers)
    try:
        rows = placement.place(job, out, engine, force=args.force, quiet=args.quiet, max_candidates=args.max_candidates)
    except placement.StopSearch as stop:
        _error(str(stop))
        return EXIT_INTERRUPTED
    feasible = [r for r in rows if r["outcome"] == "feasible"]
    if not args.quiet:
        print(f"candidates: {len(rows)}, {len(feasible)} plan end to end")
        if feasible:
            b = feasible[0]
            print(f"best: x {b['x']:g} m, y {b['y']:g} m, z {b['z']:g} m, yaw {b['yaw_deg']:g} deg; "
                  f"{b['exec_time_min']:.2f} min, margin {b['min_margin_deg']:.1f} deg, "
                  f"peak dq/dq_max {b['peak_dq_fraction']:.2f}, {b['singularities_fixed']} singularities fixed")
            print(placement.describe_score(b))
        print(f"outputs: {Path(out).absolute()}")
    if not feasible:
        _error("no candidate placement plans end to end (placements.csv says why for each)")
        return EXIT_INFEASIBLE
    return EXIT_OK


def _batch(args) -> int:
    from . import batch, placement

    paths = batch.collect_jobs(args.inputs)
    engine = placement.make_engine(args.ray, args.workers)
    if args.out.exists() and not (args.out / batch.JOURNAL).exists():
        check_target(args.out, args.force)
    try:
        rows = batch.run_batch(paths, args.out, engine, place=args.place, quiet=args.quiet, max_jobs=args.max_jobs)
    except placement.StopSearch as stop:
        _error(str(stop))
        return EXIT_INTERRUPTED
    bad = [r for r in rows if r["outcome"] != "feasible"]
    if not args.quiet:
        print(f"jobs: {len(rows)}, {len(rows) - len(bad)} planned end to end; summary: {args.out / 'summary.csv'}")
    for r in bad:
        print(f"freecover: infeasible: {r['job']} ({r['stage']}): {r['reason']}", file=sys.stderr)
    return EXIT_INFEASIBLE if bad else EXIT_OK
