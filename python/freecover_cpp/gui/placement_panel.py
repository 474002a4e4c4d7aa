"""The interface's "Find placement": runs the placement search on the edited job, shows every
candidate that plans end to end as a dot in the robot base frame (coloured by score, the best
larger), and moves the part to a candidate when its dot or its entry in the list is clicked."""

from __future__ import annotations

import threading
from concurrent.futures import Future
from typing import Any, Dict, List, Optional

import numpy as np

from .. import placement

SHOWN = 200  # dots drawn at most (the best ones)
LISTED = 10  # candidates in the dropdown


def _viridis(t: float) -> tuple:
    from matplotlib import colormaps

    r, g, b, _ = colormaps["viridis"](float(np.clip(t, 0.0, 1.0)))
    return (int(255 * r), int(255 * g), int(255 * b))


class PlacementPanel:
    """The "Placement" folder of a GuiServer and the dots in its scene."""

    def __init__(self, app: Any):
        self.app = app
        gui = app._server.gui
        with gui.add_folder("Placement", expand_by_default=False):
            self.button = gui.add_button("Find placement")
            self.text = gui.add_markdown("*Searches where to put the part (the job's `placement:` ranges).*")
            self.choice = gui.add_dropdown("candidate", ("-",), disabled=True)
            self.move = gui.add_button("Move part here", disabled=True)
        self.button.on_click(app._guarded(lambda _: self.start()))
        self.move.on_click(app._guarded(lambda _: self.move_to(self.choice.options.index(self.choice.value))))
        self._lock = threading.Lock()
        self.rows: List[Dict[str, Any]] = []  # feasible candidates, best first
        self._ctx: Optional[placement.SearchContext] = None
        self._dots: List[Any] = []

    def start(self) -> Future:
        return self.app._submit("Find placement", self._search)

    def _search(self) -> str:
        job = self.app.session.job()
        ctx = placement.load_context(job)
        space = placement.default_space(job, ctx.mesh.vertices, job.robot_model())
        rows = placement.search(ctx, space, placement.ThreadEngine(), progress=_PageProgress(self.app))
        feasible = [r for r in rows if r["outcome"] == "feasible"]
        with self._lock:
            self._ctx, self.rows = ctx, feasible
        self._draw()
        if not feasible:
            return f"Find placement: none of {len(rows)} candidates plans end to end."
        best = feasible[0]
        self.text.content = (f"**{len(feasible)} of {len(rows)}** candidates plan end to end. Best: x {best['x']:g}, "
                             f"y {best['y']:g}, z {best['z']:g} m, yaw {best['yaw_deg']:g} deg.  \n"
                             f"{placement.describe_score(best)}. Click a dot to move the part there.")
        return f"Find placement: {len(feasible)} of {len(rows)} candidates plan end to end; best score {best['score']:.3f}."

    def _draw(self) -> None:
        scene = self.app._server.scene
        for dot in self._dots:
            dot.remove()
        self._dots = []
        shown = self.rows[:SHOWN]
        if not shown:
            self.choice.disabled = self.move.disabled = True
            return
        lo, hi = shown[-1]["score"], shown[0]["score"]
        for i, r in enumerate(shown):
            t = (r["score"] - lo) / (hi - lo) if hi > lo else 1.0
            dot = scene.add_icosphere(f"/placements/{i}", radius=0.02 if i == 0 else 0.01, color=_viridis(t),
                                      position=(r["x"], r["y"], r["z"]))
            dot.on_click(self.app._guarded(lambda _, i=i: self.move_to(i)))
            self._dots.append(dot)
        labels = tuple(f"{i + 1}: x {r['x']:g} y {r['y']:g} z {r['z']:g} yaw {r['yaw_deg']:g}, score {r['score']:.3f}"
                       for i, r in enumerate(shown[:LISTED]))
        self.choice.options = labels
        self.choice.value = labels[0]
        self.choice.disabled = self.move.disabled = False

    def move_to(self, index: int) -> np.ndarray:
        """Moves the part to the index-th best feasible candidate (as the job's mesh.pose); returns
        the new mesh pose, 4x4 in the robot base frame."""
        with self._lock:
            row, ctx = self.rows[index], self._ctx
        pose = ctx.pose(placement._candidate(row))
        for i in range(3):
            self.app.set_value(f"mesh.pose.xyz.{i}", pose.xyz[i])
            self.app.set_value(f"mesh.pose.rpy_deg.{i}", pose.rpy_deg[i])
        self.app._set_status(f"Moved the part to candidate {index + 1} (score {row['score']:.3f}); Plan path plans it.")
        return pose.matrix()


class _PageProgress:
    """The search's progress on the page's progress bar and status line."""

    def __init__(self, app: Any):
        self.app = app
        self.total = self.finished = 0

    def add(self, total: int, already: int, rows) -> None:
        self.total += total
        self.finished += already

    def done(self, row, rows) -> None:
        self.finished += 1
        feasible = sum(1 for r in rows if r["outcome"] == "feasible")
        self.app._progress.value = 100.0 * self.finished / max(self.total, 1)
        self.app._status.content = f"Find placement: {self.finished} of {self.total} candidates, {feasible} feasible"
