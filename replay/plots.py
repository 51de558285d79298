"""Pictures of a virtual track: road and PSD, trajectory, speed profile and gg diagram.

Needs matplotlib (the ``plot`` extra); without it every function raises
:class:`onboard.plots.PlotUnavailable` saying how to install it. Uses the
Agg backend. Long tracks are thinned for drawing (at most ~20,000 points per
line, keeping the extremes of each bin), so a 1,000 km track plots in about
a second.

Imports numpy, :mod:`onboard` (ISO 8608, profile PSD, plot helper) and
:mod:`replay` modules.
"""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

import numpy as np

from onboard.constants import G_MPS2
from onboard.iso8608 import BAND_CENTRES_CPM, CLASSES, gd_m3, gd_n0_m3
from onboard.plots import PlotUnavailable
from replay.speed import SpeedProfile, TimeSeries
from replay.trajectory import Trajectory

__all__ = ["plot_road", "plot_speed", "plot_trajectory", "require_matplotlib"]

_MAX_POINTS = 20_000
#: One colour per class, smooth (green) to rough (dark red), as onboard's plots.
_CLASS_COLOURS = ("#006837", "#78c679", "#c2e699", "#fee08b", "#fc8d59", "#d73027",
                  "#a50026", "#4d0013")


def _pyplot() -> Any:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise PlotUnavailable("plots need matplotlib: pip install 'motoprofile[plot]', or "
                              "leave the plots out (--no-plots)") from None
    return plt


def require_matplotlib() -> None:
    """Raise :class:`onboard.plots.PlotUnavailable` now if matplotlib is missing."""
    _pyplot()


def _thin(x: np.ndarray, *ys: np.ndarray) -> tuple[np.ndarray, ...]:
    """At most ~_MAX_POINTS points: the minimum and maximum of each bin of the first y."""
    n = x.size
    if n <= _MAX_POINTS:
        return (x, *ys)
    bins = _MAX_POINTS // 2
    edges = np.linspace(0, n, bins + 1).astype(np.int64)
    y0 = ys[0]
    lo = np.array([a + int(np.argmin(y0[a:b])) for a, b in itertools.pairwise(edges)])
    hi = np.array([a + int(np.argmax(y0[a:b])) for a, b in itertools.pairwise(edges)])
    idx = np.unique(np.concatenate((lo, hi)))
    return (x[idx], *(y[idx] for y in ys))


def plot_road(path: str | Path, s_m: np.ndarray, z_m: np.ndarray, n_cpm: np.ndarray,
              psd_m3: np.ndarray, *, title: str) -> Path:
    """Elevation (first stretch) and the one-sided PSD against the ISO 8608 class lines."""
    plt = _pyplot()
    fig, (ax, axp) = plt.subplots(1, 2, figsize=(13, 4.6), layout="constrained")
    x, y = _thin(s_m, z_m)
    ax.plot(x, 1000.0 * y, lw=0.6, color="#2c7bb6")
    ax.set_xlabel("distance along the track (m)")
    ax.set_ylabel("elevation (mm)")
    ax.set_title(title)
    keep = n_cpm > 0
    axp.loglog(n_cpm[keep], psd_m3[keep], lw=0.7, color="0.2", label="Welch PSD")
    n = np.geomspace(BAND_CENTRES_CPM[0] / 2, BAND_CENTRES_CPM[-1] * 2, 50)
    for k, c in enumerate(CLASSES):
        axp.loglog(n, gd_m3(n, gd_n0_m3(k)), lw=1.0, color=_CLASS_COLOURS[k], label=c)
    axp.set_ylim(float(gd_m3(16.0, gd_n0_m3(0))) / 10.0, None)  # hide the empty band's floor
    axp.set_xlabel("spatial frequency n (cycles/m)")
    axp.set_ylabel("G_d (m^3, one-sided)")
    axp.set_title("displacement PSD and ISO 8608 class centres")
    axp.legend(ncol=3, fontsize=7)
    out = Path(path)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out


def plot_trajectory(path: str | Path, trajectory: Trajectory, *, title: str) -> Path:
    """The rebuilt trajectory in the plane."""
    plt = _pyplot()
    s = np.linspace(0.0, trajectory.length_m, min(_MAX_POINTS, int(trajectory.length_m) + 2))
    x, y = trajectory.position_m(s)
    fig, ax = plt.subplots(figsize=(7, 7), layout="constrained")
    ax.plot(x / 1000.0, y / 1000.0, lw=0.7, color="#2c7bb6")
    ax.plot([x[0] / 1000.0], [y[0] / 1000.0], "o", color="green", label="start")
    ax.plot([x[-1] / 1000.0], [y[-1] / 1000.0], "s", color="red", label="end")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (km)")
    ax.set_ylabel("y (km)")
    ax.set_title(title)
    ax.legend()
    out = Path(path)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out


def plot_speed(path: str | Path, profile: SpeedProfile, series: TimeSeries, *,
               zoom_m: float = 3000.0) -> Path:
    """Speed with v_max,c, v_max,r and v_max,s (whole track, first ``zoom_m``); gg diagram."""
    plt = _pyplot()
    lim = profile.limits
    fig = plt.figure(figsize=(14, 8), layout="constrained")
    grid = fig.add_gridspec(2, 3)
    for row, (stop, label) in enumerate(((lim.s_m[-1], "whole track"),
                                         (min(zoom_m, lim.s_m[-1]), "start"))):
        ax = fig.add_subplot(grid[row, :2])
        sel = lim.s_m <= stop
        s = lim.s_m[sel]
        vc = np.where(np.isfinite(lim.v_max_c_mps[sel]), lim.v_max_c_mps[sel], np.nan)
        for values, style, name in ((lim.v_max_r_mps[sel], dict(color="#fdae61", lw=1.0),
                                     "v_max,r"),
                                    (vc, dict(color="#abd9e9", lw=1.0), "v_max,c"),
                                    (lim.v_max_s_mps[sel], dict(color="0.5", lw=0.8, ls="--"),
                                     "v_max,s"),
                                    (profile.speed_mps[sel], dict(color="#d7191c", lw=1.0),
                                     "speed")):
            # Infinite v_max,c (straights) is drawn above the top of the axes.
            x, y = _thin(s, np.nan_to_num(values, nan=1e3, posinf=1e3))
            ax.plot(x / 1000.0, y, label=name, **style)
        ax.set_ylim(0, 1.1 * float(np.max(lim.v_max_r_mps)))
        ax.set_xlabel("distance (km)")
        ax.set_ylabel("speed (m/s)")
        ax.set_title(f"{profile.rider.name}: {label}")
        ax.legend(ncol=4, fontsize=8, loc="lower right")
    axg = fig.add_subplot(grid[:, 2])
    lat, lon = _thin(series.accel_lat_mps2, series.accel_lon_mps2)
    g = G_MPS2
    axg.plot(lat / g, lon / g, ".", ms=1.5, color="#2c7bb6", alpha=0.5)
    phi = np.linspace(0, 2 * np.pi, 200)
    r = profile.rider.friction_mps2 / g
    axg.plot(r * np.cos(phi), r * np.sin(phi), color="#d7191c", lw=1.0, label="gg circle")
    axg.set_aspect("equal")
    axg.set_xlabel("lateral acceleration (g)")
    axg.set_ylabel("longitudinal acceleration (g)")
    axg.set_title("gg diagram (10 Hz samples)")
    axg.legend(fontsize=8)
    out = Path(path)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out
