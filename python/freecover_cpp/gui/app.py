"""The operator interface (paper Section III-B, Fig. 4): a viser page on 127.0.0.1 to place S_f,
watch curve C_0, set the task, and generate, check, plan and play a coverage job.

Widgets edit the Session's job; anything slow (grid, plan) runs on one worker thread while the
page shows progress, and every error ends up as a message in the page, never in a dead server.
"""

from __future__ import annotations

import math
import threading
import time
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from typing import Any, Callable, Optional

import numpy as np
import viser

from .._core import InvalidInputError
from ..job import PATTERN_KINDS, SURFACE_TYPES, TOOL_SIDES, UNIT_SCALE
from .curve_check import CurveDiagnosis
from .placement_panel import PlacementPanel
from .robot_view import RobotView
from .scene import GRID_COLOR, SceneView, component_colors, status_colors
from .session import PlanOutcome, Session, plan_inputs
from .uv_view import render_uv_view

AXES = ("x", "y", "z")
ANGLES = ("roll", "pitch", "yaw")
PLAYBACK_SPEEDUPS = ("1x", "5x", "20x", "100x")
PLAYBACK_FPS = 30.0
ACTIONS = ("Generate grid", "Check feasibility", "Plan path")
CONTROL_PANEL_WIDTH_PX = 400  # docked right
UV_PANEL_WIDTH_PX = 420  # docked left; the 3D view gets the rest (460 px of a 1280 px window)


def _slider_step(span: float) -> float:
    """A round step (a power of ten) that divides `span` into at least a hundred steps."""
    return 10.0 ** math.floor(math.log10(max(span, 1e-9) / 100.0))


def _clean(value: float) -> float:
    """A widget's float without binary noise (0.30000000000000004 -> 0.3), for a tidy job.yaml."""
    return float(round(float(value), 9))


class GuiServer:
    """The interface for one job. Non-blocking: the viser server runs in its own threads until stop().

    The methods below the widgets are what the buttons do; they are public so that tests and
    scripts can drive the interface without a browser. Each waits for its result.
    """

    def __init__(self, session: Session, port: int = 8080, host: str = "127.0.0.1"):
        self.session = session
        self._server = viser.ViserServer(host=host, port=port, verbose=False)
        self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="freecover-gui")
        self._lock = threading.RLock()  # guards the fields below and widget syncing
        self._syncing = False  # widgets are being set from code: their callbacks must not edit the job
        self._curve: Optional[CurveDiagnosis] = None
        self._outcome: Optional[PlanOutcome] = None
        self._stop_playback = threading.Event()
        self._player: Optional[threading.Thread] = None
        self._path_shown = False  # the results show the pattern and path (Plan path), not only cells
        self._widgets: dict[str, Any] = {}  # job key -> the widget that edits it
        self._job_invalid = False  # the last edit left the job invalid (the page says why)

        job = session.job()
        mesh = session.mesh()
        vertices, faces = np.asarray(mesh.vertices), np.asarray(mesh.faces)
        self._scene = SceneView(self._server.scene, vertices, faces, session.mesh_pose())
        self._scene.frame_camera(self._server.initial_camera, vertices, session.mesh_pose())
        self._robot = RobotView(self._server.scene, job.robot_model(), job.robot.tool.matrix(),
                                np.array(job.robot.start))
        self._build_panel(vertices)
        self._update_curve()
        self._set_status(f"Loaded {job.source}. Place S_f so that curve C_0 (yellow) spans the part.")

    # -- lifecycle -----------------------------------------------------------------------------

    @property
    def port(self) -> int:
        return self._server.get_port()

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}/"

    def stop(self) -> None:
        """Stops playback, the worker and the server."""
        self._stop_playback.set()
        self._worker.shutdown(wait=True, cancel_futures=True)
        self._server.stop()

    # -- panel ---------------------------------------------------------------------------------

    def _build_panel(self, vertices: np.ndarray) -> None:
        gui = self._server.gui
        gui.configure_theme(titlebar_content=None, control_width="large")
        # Docked, the controls take their own strip instead of floating over the 3D view's right half,
        # so the 3D view (and its camera's centre) is the space between the uv view and the controls.
        gui.main_panel.dock_right()
        gui.main_panel.set_width(CONTROL_PANEL_WIDTH_PX)
        units = self.session.get("mesh.units")
        scale = UNIT_SCALE[units]
        lo, hi = vertices.min(axis=0) / scale, vertices.max(axis=0) / scale
        margin = 0.5 * float(np.linalg.norm(hi - lo))

        with gui.add_folder("Surface and S_f"):
            self._dropdown("surface type", "surface.type", SURFACE_TYPES, self._update_curve)
            self._dropdown("tool side", "surface.tool_side", TOOL_SIDES)
            for i, axis in enumerate(AXES):
                self._slider(f"S_f {axis} ({units})", f"surface.frame.xyz.{i}", lo[i] - margin, hi[i] + margin,
                             _slider_step(2 * margin), self._update_curve)
            for i, angle in enumerate(ANGLES):
                self._slider(f"S_f {angle} (deg)", f"surface.frame.rpy_deg.{i}", -180.0, 180.0, 0.5, self._update_curve)
            suggest = gui.add_button("Suggest")  # fits the three types and moves the sliders to the best S_f
            suggest.on_click(self._guarded(lambda _: self.suggest_frame()))
            self._curve_text = gui.add_markdown("")
        with gui.add_folder("Mesh pose (robot base frame)", expand_by_default=False):
            for i, axis in enumerate(AXES):
                self._slider(f"mesh {axis} (m)", f"mesh.pose.xyz.{i}", -1.2, 1.2, 0.005, self._update_mesh_pose)
            for i, angle in enumerate(ANGLES):
                self._slider(f"mesh {angle} (deg)", f"mesh.pose.rpy_deg.{i}", -180.0, 180.0, 0.5, self._update_mesh_pose)
        with gui.add_folder("Task"):
            self._number("offset d (m)", "task.offset", 0.005)
            self._number("alpha (deg)", "task.max_angle_deg", 0.5)
            self._number("du (m)", "task.cell.0", 0.001)
            self._number("dv (m)", "task.cell.1", 0.001)
            self._dropdown("pattern", "task.pattern.kind", PATTERN_KINDS)
            self._number("spacing (m)", "task.pattern.spacing", 0.005)
            self._direction_text()
            self._number("speed (m/s)", "task.speed", 0.01)
            self._number("joint step (deg)", "feasibility.step_deg", 0.1)
        with gui.add_folder("Plan"):
            self._actions = {name: gui.add_button(name) for name in ACTIONS}
            for name, button in self._actions.items():
                button.on_click(self._guarded(lambda _, name=name: self._start_action(name)))
            self._progress = gui.add_progress_bar(0.0, visible=False)
            self._status = gui.add_markdown("")
        self._placement = PlacementPanel(self)
        with gui.add_folder("Results"):
            self._color_by = gui.add_dropdown("colour cells by", ("component", "reachability"))
            self._color_by.on_update(self._guarded(lambda _: self._draw_outcome()))
            self._time = gui.add_slider("time (s)", 0.0, 1.0, 0.01, 0.0, disabled=True)
            self._time.on_update(self._guarded(lambda _: self._show_time(self._time.value)))
            self._speedup = gui.add_dropdown("playback speed", PLAYBACK_SPEEDUPS, initial_value="5x")
            self._play = gui.add_button("Play", disabled=True)
            self._play.on_click(self._guarded(lambda _: self.toggle_play()))
        with gui.add_folder("Save"):
            self._save_path = gui.add_text("job file", str(Path.cwd() / f"{self.session.source_job.path.stem}_gui.yaml"))
            save = gui.add_button("Save job")
            save.on_click(self._guarded(lambda _: self._report_save(self.save_job(self._save_path.value))))
        uv_panel = gui.add_panel()
        with uv_panel.add_tab("Flattened uv view"):  # paper Fig. 10
            self._uv_image = gui.add_image(np.full((320, 420, 3), 255, dtype=np.uint8), format="png")
            # The plan's figures under its picture: the docked panel has the room the controls have not.
            self._metrics = gui.add_markdown("*No plan yet.*")
        uv_panel.dock_left()
        uv_panel.set_width(UV_PANEL_WIDTH_PX)

    def _bind(self, handle: Any, key: str, convert: Callable[[Any], Any], then: Optional[Callable[[], None]]) -> None:
        """Writes the widget's value to the job at `key` whenever the user changes it, then calls `then`."""

        def changed(_event: Any) -> None:
            if self._syncing:
                return
            self.session.set(key, convert(handle.value))
            if then is not None:
                then()
            self._check_job()

        handle.on_update(self._guarded(changed))
        self._widgets[key] = handle

    def _slider(self, label: str, key: str, low: float, high: float, step: float,
                then: Optional[Callable[[], None]] = None) -> None:
        value = float(self.session.get(key))
        handle = self._server.gui.add_slider(label, min(low, value), max(high, value), step, value)
        self._bind(handle, key, _clean, then)

    def _number(self, label: str, key: str, step: float) -> None:
        handle = self._server.gui.add_number(label, float(self.session.get(key)), step=step)
        self._bind(handle, key, _clean, None)

    def _dropdown(self, label: str, key: str, options: tuple[str, ...], then: Optional[Callable[[], None]] = None) -> None:
        handle = self._server.gui.add_dropdown(label, options, initial_value=self.session.get(key))
        self._bind(handle, key, str, then)

    def _direction_text(self) -> None:
        """Raster start direction: a number in degrees, or 'auto' for the Section V search."""
        handle = self._server.gui.add_text("direction (deg or auto)", str(self.session.get("task.pattern.direction_deg")))

        def parse(text: str) -> Any:
            text = text.strip()
            if text.lower() == "auto":
                return "auto"
            try:
                return _clean(float(text))
            except ValueError:
                raise ValueError(f"direction must be a number of degrees or 'auto', got {text!r}") from None

        self._bind(handle, "task.pattern.direction_deg", parse, None)

    def _guarded(self, callback: Callable[[Any], None]) -> Callable[[Any], None]:
        """Wraps a widget callback so that any error becomes a message in the page."""

        def run(event: Any) -> None:
            try:
                callback(event)
            except Exception as exc:  # noqa: BLE001 - the page must survive every bad value
                self._set_status(f"**Error:** {exc}", error=True)

        return run

    def _check_job(self) -> None:
        """Says at once when an edit made the job invalid, and when it is valid again."""
        try:
            self.session.job()
        except InvalidInputError as exc:
            self._set_status(f"**Error:** {exc}", error=True)
            self._job_invalid = True
            return
        if self._job_invalid:
            self._job_invalid = False
            self._set_status("The job is valid again.")

    def _set_status(self, text: str, error: bool = False) -> None:
        self._status.content = text
        if error:
            for client in self._server.get_clients().values():
                client.add_notification("freecover", text.replace("**", ""), color="red", auto_close_seconds=8.0)

    # -- live feedback -------------------------------------------------------------------------

    def _update_curve(self) -> None:
        """Recomputes curve C_0 for the current S_f and shows it with its length and warnings."""
        with self._lock:
            self._scene.set_surface_frame(self.session.surface_frame())
            curve = self.session.curve()
            self._curve = curve
            self._scene.show_curve(curve.points)
            lines = [f"**Curve C_0:** {1000 * curve.length:.0f} mm, {len(curve.points)} points"]
            lines += [f"⚠️ {warning}" for warning in curve.warnings]
            self._curve_text.content = "  \n".join(lines)

    def _update_mesh_pose(self) -> None:
        self._scene.set_mesh_pose(self.session.mesh_pose())

    # -- actions -------------------------------------------------------------------------------

    def _start_action(self, name: str) -> Future:
        work = {"Generate grid": self._do_generate_grid, "Check feasibility": self._do_check_feasibility,
                "Plan path": self._do_plan_path}[name]
        return self._submit(name, work)

    def _submit(self, name: str, work: Callable[[], str]) -> Future:
        """Runs `work` on the worker thread with the progress bar showing; its return value or error
        becomes the status message. The future resolves to work's value (or raises its error)."""

        def run() -> str:
            self._set_busy(True)
            self._set_status(f"{name}...")
            try:
                message = work()
                self._set_status(message)
                return message
            except Exception as exc:
                self._set_status(f"**{name} failed:** {exc}", error=True)
                raise
            finally:
                self._set_busy(False)

        return self._worker.submit(run)

    def _set_busy(self, busy: bool) -> None:
        """Shows the progress bar and greys out the action buttons while the worker runs."""
        for button in self._actions.values():
            button.disabled = busy
        self._progress.value, self._progress.animated, self._progress.visible = 0.0, True, busy

    def _progress_callback(self, name: str) -> Callable[[str, float], None]:
        last = [0.0]

        def report(stage: str, fraction: float) -> None:
            now = time.monotonic()
            if now - last[0] > 0.1 or fraction >= 1.0:  # the page needs no more than ~10 updates a second
                last[0] = now
                self._progress.value = float(np.clip(100.0 * fraction, 0.0, 100.0))
                self._status.content = f"{name}: {stage} {100 * fraction:.0f}%"

        return report

    def _do_generate_grid(self) -> str:
        grid = self.session.grid()
        du, dv = self.session.job().task.cell
        with self._lock:
            self._clear_results()
            self._scene.show_grid(np.asarray(grid.points), min(du, dv))
            uv, jk = np.asarray(grid.uv), np.asarray(grid.jk)
            colors = np.tile(np.array([GRID_COLOR], dtype=np.uint8), (len(uv), 1))
            self._uv_image.image = render_uv_view(jk, uv, colors, (du, dv), boundary=[np.asarray(b) for b in grid.boundary],
                                                  title=f"uv grid: {len(uv)} cells")
        return f"Grid: {len(uv)} cells of {1000 * du:.0f} x {1000 * dv:.0f} mm."

    def _clear_results(self) -> None:
        """Hides the drawn plan (cells, pattern, path) and stops its playback: a new grid replaces it."""
        self._stop_playback.set()
        self._path_shown = False
        self._scene.show_cells(None, None, 0.0)
        self._scene.show_pattern(None)
        self._scene.show_tcp_path(None)
        self._scene.show_spot_speed(None, None, None, 1.0)
        self._scene.show_coat(None)
        self._time.disabled = self._play.disabled = True

    def _planned(self, name: str) -> PlanOutcome:
        """The plan of the current job: the last one if the job has not changed since, else a new one."""
        job = self.session.job()
        with self._lock:
            if self._outcome is not None and plan_inputs(self._outcome.job) == plan_inputs(job):
                return self._outcome
        outcome = self.session.plan(progress=self._progress_callback(name))
        with self._lock:
            self._outcome = outcome
        return outcome

    def _do_check_feasibility(self) -> str:
        outcome = self._planned("Check feasibility")
        self._draw_outcome(path=False)
        result = outcome.result
        reached = int(np.sum(np.asarray(result.cell_component) >= 0))
        text = f"Feasibility: {reached} of {len(result.cell_component)} cells reached, {result.num_components} component(s)."
        return text if result.feasible or result.failed_stage != "feasibility" else f"{text} Infeasible: {result.reason}"

    def _do_plan_path(self) -> str:
        outcome = self._planned("Plan path")
        self._draw_outcome(path=True)
        result = outcome.result
        if not result.feasible:
            return f"**Infeasible** ({result.failed_stage}): {result.reason}"
        return f"Planned: {len(result.wp_points)} waypoints, {result.traj_time[-1]:.1f} s of motion. Press Play."

    # -- results -------------------------------------------------------------------------------

    def _draw_outcome(self, path: Optional[bool] = None) -> None:
        """Draws the last plan: cells coloured as chosen, and (when `path`, default: as last drawn) the
        pattern, TCP path and trajectory."""
        with self._lock:
            outcome = self._outcome
            if outcome is None:
                return
            result = outcome.result
            path = self._path_shown if path is None else path
            self._path_shown = path
            colors = (status_colors(list(result.cell_status)) if self._color_by.value == "reachability"
                      else component_colors(result.cell_component))
            cell = min(result.du, result.dv)
            self._scene.show_grid(None, cell)
            self._scene.show_cells(np.asarray(result.cell_points), colors, cell)
            pattern_uv = np.asarray(result.wp_uv) if path else None
            self._uv_image.image = render_uv_view(np.asarray(result.cell_jk), np.asarray(result.cell_uv), colors,
                                                  (result.du, result.dv), pattern_uv=pattern_uv,
                                                  boundary=[np.asarray(b) for b in result.uv_boundary],
                                                  title=f"uv grid by {self._color_by.value}, pattern in red")
            poses = np.asarray(result.poses)
            self._scene.show_pattern(np.asarray(result.wp_points) if path else None,
                                     poses[:, :3, 3] if len(poses) == len(result.wp_points) else None, cell)
            self._scene.show_tcp_path(poses[:, :3, 3] if path and len(poses) else None)
            timed = path and len(result.traj_time) > 0
            self._scene.show_spot_speed(np.asarray(result.traj_spot) if timed else None, np.asarray(result.traj_spot_speed),
                                        np.asarray(result.traj_spray), outcome.job.task.speed, cell)
            coat = np.asarray(result.coat_thickness)
            self._scene.show_coat(coat if path and len(coat) else None)
            self._metrics.content = metrics_markdown(outcome.report)
            has_motion = bool(path and result.feasible and len(result.traj_time) > 1)
            self._time.disabled = self._play.disabled = not has_motion
            if has_motion:
                self._time.max = float(result.traj_time[-1])
                self._time.step = max(float(result.traj_time[-1]) / 1000.0, 1e-3)
                self._show_time(min(self._time.value, self._time.max))  # the arm where the motion is now

    def _show_time(self, t: float) -> Optional[np.ndarray]:
        """Puts the robot where the trajectory is at time t (s), joint-wise linear between samples;
        returns the TCP pose drawn (4x4, world), None without a trajectory."""
        with self._lock:
            if self._outcome is None or len(self._outcome.result.traj_time) == 0:
                return None
            times, q = np.asarray(self._outcome.result.traj_time), np.asarray(self._outcome.result.traj_q)
        with self._server.atomic():
            return self._robot.show(np.array([np.interp(t, times, q[:, j]) for j in range(q.shape[1])]))

    def toggle_play(self) -> None:
        """Starts the trajectory playback from the time slider's position, or stops it."""
        if self._player is not None and self._player.is_alive():
            self._stop_playback.set()
            return
        self._stop_playback.clear()
        self._player = threading.Thread(target=self._playback, name="freecover-gui-playback", daemon=True)
        self._player.start()

    def wait_for_playback(self, timeout_s: float) -> None:
        """Blocks until the playback started by toggle_play() ends (or timeout_s passes)."""
        if self._player is not None:
            self._player.join(timeout_s)

    def _playback(self) -> None:
        self._play.label = "Pause"
        try:
            end = self._time.max
            start = 0.0 if self._time.value >= end else self._time.value
            began = time.monotonic()
            while not self._stop_playback.wait(1.0 / PLAYBACK_FPS):
                speedup = float(self._speedup.value.rstrip("x"))
                t = start + speedup * (time.monotonic() - began)
                if t >= end:
                    self._time.value = end  # exactly the slider's end: a rounded time may lie past it
                    break
                self._time.value = round(t, 3)
        finally:
            self._play.label = "Play"

    # -- the API the buttons use (blocking) ------------------------------------------------------

    def set_surface_frame(self, xyz: tuple[float, float, float], rpy_deg: tuple[float, float, float]) -> None:
        """Moves S_f (xyz in mesh units, roll-pitch-yaw in degrees, mesh frame) as the sliders do."""
        values = {f"surface.frame.xyz.{i}": _clean(v) for i, v in enumerate(xyz)}
        values.update({f"surface.frame.rpy_deg.{i}": _clean(v) for i, v in enumerate(rpy_deg)})
        with self._lock:
            self._syncing = True
            try:
                for key, value in values.items():
                    self.session.set(key, value)
                    self._widgets[key].value = value
            finally:
                self._syncing = False
            self._update_curve()

    def suggest_frame(self) -> Any:
        """Fits SoT, SoR and SoTR to the mesh (freecover_cpp.suggest), sets the surface type and moves the
        S_f sliders to the best fit; returns the fits, best first."""
        from ..suggest import suggest

        fits = suggest(self.session.mesh())
        best = fits[0]
        scale = UNIT_SCALE[self.session.get("mesh.units")]
        self.set_value("surface.type", best.type)
        self.set_surface_frame(tuple(best.frame[:3, 3] / scale), tuple(best.rpy_deg()))
        self._set_status(f"Suggested {best.type} (score {best.score_deg:.2f} deg; " +
                         ", ".join(f"{f.type} {f.score_deg:.2f}" for f in fits[1:]) + ")")
        return fits

    def set_value(self, key: str, value: Any) -> None:
        """Sets a job value at a dotted job.yaml key ("task.offset") as its widget does."""
        with self._lock:
            self._syncing = True
            try:
                self.session.set(key, value)
                if key in self._widgets:
                    self._widgets[key].value = value
            finally:
                self._syncing = False
        if key.startswith("surface."):
            self._update_curve()
        elif key.startswith("mesh.pose."):
            self._update_mesh_pose()

    def show_time(self, t: float) -> Optional[np.ndarray]:
        """Moves the time slider and the robot to t (s) of the trajectory; returns the TCP pose drawn."""
        self._time.value = t
        return self._show_time(t)

    def curve_c0(self) -> np.ndarray:
        """The curve C_0 shown now, (K,3), mesh frame, m."""
        with self._lock:
            return np.array(self._curve.points) if self._curve is not None else np.zeros((0, 3))

    def curve_diagnosis(self) -> Optional[CurveDiagnosis]:
        with self._lock:
            return self._curve

    def generate_grid(self) -> str:
        return self._start_action("Generate grid").result()

    def check_feasibility(self) -> str:
        return self._start_action("Check feasibility").result()

    def plan_path(self) -> str:
        return self._start_action("Plan path").result()

    def find_placement(self) -> str:
        """Runs the placement search (the "Find placement" button) and shows the feasible region."""
        return self._placement.start().result()

    def move_to_placement(self, index: int) -> np.ndarray:
        """Moves the part to the index-th best placement found (clicking its dot); returns the mesh pose."""
        return self._placement.move_to(index)

    def save_job(self, path: str | Path) -> Path:
        """Writes the edited job (Session.save) where `run` reproduces it; returns the file written.
        A plan of the same inputs is filed under the saved job, so its report is the one `run` writes."""
        saved = self.session.save(path)
        with self._lock:
            if self._outcome is not None and plan_inputs(self._outcome.job) == plan_inputs(saved):
                self._outcome = self._outcome.for_job(saved)
        return saved.path

    def _report_save(self, path: Path) -> None:
        self._set_status(f"Saved {path}; `python -m freecover_cpp run {path}` reproduces this plan.")

    def last_report(self) -> Optional[dict]:
        """The report (as `run` writes to report.json) of the last plan, or None."""
        with self._lock:
            return None if self._outcome is None else self._outcome.report

    def status(self) -> str:
        """The message line of the page."""
        return self._status.content


def metrics_markdown(report: dict) -> str:
    """The report's headline figures as a markdown table for the Results panel."""
    rows = [("feasible", "yes" if report.get("feasible") else f"no: {report.get('reason', '')}")]
    # A stage that did not run has null for its section (build_report).
    grid, pattern, path = (report.get(key) or {} for key in ("grid", "pattern", "path"))
    rows += [("cells", grid.get("cells")), ("components", grid.get("components")),
             ("pattern", f"{pattern['kind']}, {pattern['waypoints']} waypoints" if pattern else None),
             ("direction (deg)", pattern.get("direction_deg"))]
    labels = {"singularities_found": "singularities found", "singularities_fixed": "singularities fixed",
              "max_psi_deg": "max psi (deg)", "avg_psi_deg": "avg psi (deg)", "max_speed_cm_s": "max speed (cm/s)",
              "avg_speed_cm_s": "avg speed (cm/s)", "avg_accel_cm_s2": "avg accel (cm/s²)",
              "exec_time_min": "execution time (min)"}
    rows += [(label, path.get(key)) for key, label in labels.items() if key in path]
    coat = report.get("coat") or {}
    rows += [(label, coat.get(key)) for key, label in (("mean_um", "coat mean (um)"), ("cv", "coat CV"),
                                                        ("within_10pct", "coat area within +-10 %")) if key in coat]
    body = "\n".join(f"| {name} | {_format(value)} |" for name, value in rows)
    return "| metric | value |\n|---|---|\n" + body


def _format(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.3g}"
    return "-" if value is None else str(value)
