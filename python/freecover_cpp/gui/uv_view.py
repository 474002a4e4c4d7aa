"""The flattened uv view (paper Fig. 10): uv-cells and the pattern drawn with straight u, v axes."""

from __future__ import annotations

from typing import Optional, Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

PATTERN_COLOR = "#d62728"


def render_uv_view(cell_jk: np.ndarray, cell_uv: np.ndarray, cell_colors: np.ndarray, cell_size: tuple[float, float],
                   pattern_uv: Optional[np.ndarray] = None, boundary: Sequence[np.ndarray] = (),
                   title: str = "uv grid", size_px: tuple[int, int] = (420, 320)) -> np.ndarray:
    """An RGB image (H, W, 3, uint8) of the uv domain in millimetres: each cell (grid index (j, k),
    centre uv in m, colour uint8 RGB, du x dv m) as a square, the boundary polygons (m) and the pattern in red."""
    dpi = 100
    figure = Figure(figsize=(size_px[0] / dpi, size_px[1] / dpi), dpi=dpi)
    canvas = FigureCanvasAgg(figure)
    ax = figure.add_axes((0.14, 0.14, 0.82, 0.76))
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("u (mm)", fontsize=8)
    ax.set_ylabel("v (mm)", fontsize=8)
    ax.tick_params(labelsize=7)
    if len(cell_jk):
        ax.imshow(_cell_raster(cell_jk, cell_colors), origin="lower", interpolation="nearest",
                  extent=_raster_extent_mm(cell_jk, cell_uv, cell_size))
    for polygon in boundary:
        ring = 1000.0 * np.vstack([polygon, polygon[:1]])
        ax.plot(ring[:, 0], ring[:, 1], color="0.3", linewidth=0.8)
    if pattern_uv is not None and len(pattern_uv):
        mm = 1000.0 * np.asarray(pattern_uv, dtype=float)
        ax.plot(mm[:, 0], mm[:, 1], color=PATTERN_COLOR, linewidth=1.0)
    ax.set_aspect("equal")
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[:, :, :3].copy()


def _cell_raster(cell_jk: np.ndarray, cell_colors: np.ndarray) -> np.ndarray:
    """RGBA image with one pixel per grid position (row k, column j), transparent where no cell is."""
    jk = np.asarray(cell_jk, dtype=int)
    jk = jk - jk.min(axis=0)
    raster = np.zeros((jk[:, 1].max() + 1, jk[:, 0].max() + 1, 4), dtype=np.uint8)
    raster[jk[:, 1], jk[:, 0], :3] = cell_colors
    raster[jk[:, 1], jk[:, 0], 3] = 255
    return raster


def _raster_extent_mm(cell_jk: np.ndarray, cell_uv: np.ndarray, cell_size: tuple[float, float]) -> tuple[float, ...]:
    """(left, right, bottom, top) of the raster in mm: outer edges of the first and last cells."""
    jk = np.asarray(cell_jk, dtype=int)
    du, dv = cell_size
    # Cell centres are at (j + 0.5) du + u_min, so any cell gives the lower corner.
    corner = np.asarray(cell_uv[0], dtype=float) - (jk[0] - jk.min(axis=0) + 0.5) * np.array([du, dv])
    span = (jk.max(axis=0) - jk.min(axis=0) + 1) * np.array([du, dv])
    return tuple(1000.0 * np.array([corner[0], corner[0] + span[0], corner[1], corner[1] + span[1]]))
