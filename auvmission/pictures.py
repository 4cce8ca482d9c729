"""Pictures and grids of a certainty map: PNG (like the paper's figures 4, 6 and 7) and an ESRI
ASCII grid with its ``.prj``, which QGIS opens in the plan's CRS.

Each function returns the file's contents; :mod:`auvmission.outputs` writes them. Matplotlib
draws with SIGINT and SIGTERM held back and an interrupt is delivered when the picture is done:
an interrupt inside matplotlib can surface as another error (``ValueError: Invalid bounding
box`` was seen) or leave its state broken.
"""

from __future__ import annotations

import functools
import io
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np
from numpy.typing import NDArray
from pyproj import CRS

from auvmission.certainty import CertaintyMap
from auvmission.holding import deliver, signals_held

if TYPE_CHECKING:
    from auvmission.calibration import Calibration

__all__ = [
    "ascii_grid",
    "calibration_png",
    "certainty_png",
    "sigma_png",
]

F = TypeVar("F", bound=Callable[..., Any])


def _interrupts_held(func: F) -> F:
    """Run ``func`` with SIGINT/SIGTERM held back; deliver one that arrived afterwards."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        with signals_held() as caught:
            result = func(*args, **kwargs)
        deliver(caught)
        return result

    return wrapper  # type: ignore[return-value]


def _figure(width_in: float, height_in: float) -> tuple[Any, Any]:
    """A figure and its axes, made without pyplot: a caller's matplotlib backend and pyplot's
    figures are left as they are (a notebook keeps plotting inline)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in), dpi=110)
    return fig, fig.subplots()


def _png(fig: Any) -> bytes:
    """A figure as PNG bytes (rendered by Agg, whatever backend the process has chosen)."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", bbox_inches="tight")
    return buffer.getvalue()


def _grid(cmap: CertaintyMap, values: NDArray[np.float64]) -> NDArray[np.float64]:
    ws = cmap.workspace
    grid = np.full(ws.grid.shape, np.nan)
    i, j = ws.ij
    grid[i, j] = values
    return grid


@_interrupts_held
def certainty_png(cmap: CertaintyMap, *, title: str = "") -> bytes:
    """P(Z >= D_min) in the track frame, as PNG: yellow where the certainty C is met."""
    grid = _grid(cmap, cmap.probability)
    ws = cmap.workspace
    u0, v0 = ws.origin_uv
    nu, nv = grid.shape
    extent = (v0 - v0, nv * ws.cell_m[1], u0 - u0, nu * ws.cell_m[0])
    fig, ax = _figure(6, 6)
    image = ax.imshow(
        grid,
        origin="lower",
        extent=extent,
        vmin=0,
        vmax=1,
        cmap="viridis",
        aspect="equal",
        interpolation="nearest",
    )
    if min(nu, nv) >= 2:  # a contour needs two rows and two columns of cells (a 3 m area has one)
        ax.contour(
            np.linspace(0, nv * ws.cell_m[1], nv),
            np.linspace(0, nu * ws.cell_m[0], nu),
            np.nan_to_num(grid, nan=1.0),
            levels=[cmap.certainty],
            colors="red",
            linewidths=0.6,
        )
    fig.colorbar(image, ax=ax, label="P(Z >= Dmin)")
    ax.set_xlabel("cross-track (m)")
    ax.set_ylabel("along-track (m)")
    ax.set_title(title or f"{cmap.observations}: mean {cmap.mean:.2%}, MinRatio {cmap.min_ratio:.2%}")
    return _png(fig)


@_interrupts_held
def sigma_png(
    t_s: NDArray[np.float64],
    sigma_m: NDArray[np.float64],
    fixes_s: NDArray[np.float64],
    *,
    max_sigma_m: float,
) -> bytes:
    """Localisation error along the mission with the surfacings, as PNG (like the paper's
    figure 7)."""
    fig, ax = _figure(7, 3)
    ax.plot(t_s, sigma_m, lw=1)
    ax.axhline(max_sigma_m, color="red", lw=0.8, ls="--", label="max_sigma_m")
    for t in fixes_s[1:]:
        ax.axvline(t, color="grey", lw=0.5)
    ax.set_xlabel("mission time (s)")
    ax.set_ylabel("1-sigma position error (m)")
    ax.set_title(f"mean {sigma_m.mean():.2f} m, {len(fixes_s) - 1} surfacings")
    ax.legend(loc="upper left")
    return _png(fig)


def ascii_grid(cmap: CertaintyMap, crs: str) -> tuple[str, str]:
    """P(Z >= D_min) as an ESRI ASCII grid in the plan's CRS: the ``.asc`` and ``.prj`` texts.

    An ASCII grid is north-up: the map is resampled onto square cells of the cross-track cell
    size by nearest cell centre (the grid cells are rotated with the transects).
    """
    ws = cmap.workspace
    size = min(ws.cell_m)
    xmin, ymin = ws.xy.min(axis=0) - size
    xmax, ymax = ws.xy.max(axis=0) + size
    ncols = int(np.ceil((xmax - xmin) / size))
    nrows = int(np.ceil((ymax - ymin) / size))

    xs = xmin + (np.arange(ncols) + 0.5) * size
    ys = ymax - (np.arange(nrows) + 0.5) * size
    gx, gy = np.meshgrid(xs, ys)
    from auvmission.pattern import to_track_frame

    uv = to_track_frame(np.column_stack([gx.ravel(), gy.ravel()]), ws.angle_deg)
    i = np.floor((uv[:, 0] - ws.origin_uv[0]) / ws.cell_m[0]).astype(np.int64)
    j = np.floor((uv[:, 1] - ws.origin_uv[1]) / ws.cell_m[1]).astype(np.int64)
    inside = (i >= 0) & (i < ws.grid.shape[0]) & (j >= 0) & (j < ws.grid.shape[1])
    cell = np.full(len(uv), -1)
    cell[inside] = ws.grid[i[inside], j[inside]]
    values = np.where(cell >= 0, cmap.probability[np.maximum(cell, 0)], -9999.0)
    header = (
        f"ncols {ncols}\nnrows {nrows}\nxllcorner {xmin:.3f}\nyllcorner {ymin:.3f}\n"
        f"cellsize {size}\nNODATA_value -9999\n"
    )
    body = io.StringIO()
    np.savetxt(body, values.reshape(nrows, ncols), fmt="%.6f")
    return header + body.getvalue(), CRS.from_user_input(crs).to_wkt("WKT1_ESRI")


@_interrupts_held
def calibration_png(tables: dict[str, Calibration], *, runs: int) -> bytes:
    """Reliability diagram, as PNG: the replay's observed frequency against each model's
    prediction."""
    fig, ax = _figure(5, 5)
    ax.plot([0, 1], [0, 1], color="grey", lw=0.8, ls="--", label="perfect calibration")
    for name, table in tables.items():
        pred = [r.predicted_mean for r in table.reliability]
        obs = [r.observed_mean for r in table.reliability]
        ax.plot(pred, obs, marker="o", label=f"{name} (MAD {table.mean_abs_difference:.1e})")
    lo = min(0.9, *(r.predicted_mean for t in tables.values() for r in t.reliability))
    ax.set_xlim(lo, 1.0)
    ax.set_ylim(lo, 1.0)
    ax.set_xlabel("predicted P(Z >= Dmin) (bin mean)")
    ax.set_ylabel(f"observed frequency in {runs} replays")
    ax.legend(loc="lower right")
    return _png(fig)
