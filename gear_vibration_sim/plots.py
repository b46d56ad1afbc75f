"""Matplotlib figures of the paper's panels (Wang et al., Figs. 2, 3, 7-11, 13-26).

Every function takes data that the core or ``analysis`` computed and returns a
:class:`matplotlib.figure.Figure`; nothing here computes physics. Figures are built without
``pyplot`` (no global state, no display needed) and rendered by the Agg canvas, so they work
in a headless process and in threads. :func:`save` writes a PNG.

Units: the core is SI; the axes show the unit they plot (lengths of the tooth surface in mm
and µm, stiffness in N/m, the dynamic response dimensionless as in the paper's Figs. 13-26).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

PANEL_SIZE = (5.0, 3.6)
"""Size of a one-panel figure, inches."""
DPI = 100
"""Resolution of saved PNGs (a one-panel PNG is 500 x 360 px)."""


def new_figure(size: tuple[float, float] = PANEL_SIZE) -> Figure:
    """An empty figure attached to an Agg canvas."""
    fig = Figure(figsize=size, dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save(fig: Figure, path: str | Path) -> Path:
    """Write ``fig`` as a PNG to ``path`` (format from the figure, not the file name)."""
    fig.savefig(path, format="png", dpi=DPI)
    return Path(path)


# --- panel drawing on one Axes --------------------------------------------------------------

def draw_curves(ax: Axes, x: np.ndarray, curves: Mapping[str, np.ndarray], *, xlabel: str,
                ylabel: str, title: str = "") -> None:
    """Line plot of one or more curves over the same abscissa (legend when more than one)."""
    for label, y in curves.items():
        ax.plot(x, y, lw=1.0, label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    if len(curves) > 1:
        ax.legend(fontsize="small")
    ax.grid(True, lw=0.3)


def draw_time_history(ax: Axes, time: np.ndarray, dte: np.ndarray, *,
                      xlabel: str = "dimensionless time τ") -> None:
    """Time history of the relative displacement p (paper Figs. 15-20, 23-26, panel a)."""
    ax.plot(time, dte, lw=0.8)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("relative displacement p")
    ax.set_title("time history")
    ax.grid(True, lw=0.3)


def draw_phase_portrait(ax: Axes, dte: np.ndarray, dte_velocity: np.ndarray) -> None:
    """Phase portrait (p, p') (panel b)."""
    ax.plot(dte, dte_velocity, lw=0.5)
    ax.set_xlabel("p")
    ax.set_ylabel("p'")
    ax.set_title("phase portrait")
    ax.grid(True, lw=0.3)


def draw_spectrum(ax: Axes, frequency: np.ndarray, amplitude: np.ndarray, *,
                  xlabel: str = "frequency / mesh frequency") -> None:
    """Amplitude spectrum of p (panel c)."""
    ax.plot(frequency, amplitude, lw=0.8)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("amplitude of p")
    ax.set_title("amplitude spectrum")
    ax.set_xlim(0.0, float(frequency[-1]) if len(frequency) else 1.0)
    ax.grid(True, lw=0.3)


def _limits(values: np.ndarray, margin: float = 0.05) -> tuple[float, float]:
    lo, hi = float(np.min(values)), float(np.max(values))
    pad = margin * (hi - lo) if hi > lo else max(margin * abs(lo), 1e-3)
    return lo - pad, hi + pad


def draw_poincare(ax: Axes, dte: np.ndarray, dte_velocity: np.ndarray, *,
                  frame: tuple[np.ndarray, np.ndarray] | None = None) -> None:
    """Poincaré section (p, p'), one point per forcing period (panel d).

    ``frame``: the phase-portrait data whose extent the axes take, so that a periodic section
    (a few points) is shown where it lies on the orbit, not magnified around itself.
    """
    ax.plot(dte, dte_velocity, ".", ms=2.5)
    ax.ticklabel_format(useOffset=False)
    if frame is not None:
        ax.set_xlim(*_limits(frame[0]))
        ax.set_ylim(*_limits(frame[1]))
    ax.set_xlabel("p")
    ax.set_ylabel("p'")
    ax.set_title(f"Poincaré section ({len(dte)} points)")
    ax.grid(True, lw=0.3)


def draw_bifurcation(ax: Axes, values: np.ndarray, dte: np.ndarray, *, parameter: str) -> None:
    """Bifurcation diagram: Poincaré points of p against the swept parameter (Figs. 13, 21)."""
    ax.plot(values, dte, ".", color="k", ms=1.0, alpha=0.5, mec="none")
    ax.set_xlabel(parameter)
    ax.set_ylabel("p (Poincaré section)")
    ax.grid(True, lw=0.3)


def draw_lyapunov(ax: Axes, values: np.ndarray, exponent: np.ndarray, *, parameter: str) -> None:
    """Largest Lyapunov exponent against the swept parameter, zero line in red (Figs. 14, 22)."""
    ax.plot(values, exponent, lw=0.8, color="C0")
    ax.axhline(0.0, color="r", lw=0.8)
    ax.set_xlabel(parameter)
    ax.set_ylabel("largest Lyapunov exponent (per unit τ)")
    ax.grid(True, lw=0.3)


# --- one-panel figures ------------------------------------------------------------------------

def curves_figure(x: np.ndarray, curves: Mapping[str, np.ndarray], *, xlabel: str,
                  ylabel: str, title: str = "",
                  xlim: tuple[float, float] | None = None) -> Figure:
    """A line plot of named curves (Figs. 2, 7-11)."""
    fig = new_figure()
    ax = fig.add_subplot()
    draw_curves(ax, x, curves, xlabel=xlabel, ylabel=ylabel, title=title)
    if xlim is not None:
        ax.set_xlim(*xlim)
    return fig


def surface_figure(x: np.ndarray, y: np.ndarray, z: np.ndarray, *, unit: str,
                   title: str = "") -> Figure:
    """3-D view of a surface height field ``z[i, j]`` over ``x[j]``, ``y[i]`` (Fig. 3)."""
    fig = new_figure((5.0, 4.2))
    ax = fig.add_subplot(projection="3d")
    gx, gy = np.meshgrid(x, y)
    ax.plot_surface(gx, gy, z, cmap="viridis", linewidth=0, antialiased=False,
                    rcount=min(len(y), 80), ccount=min(len(x), 80))
    ax.set_xlabel(f"x ({unit})")
    ax.set_ylabel(f"y ({unit})")
    ax.set_zlabel(f"z ({unit})")
    if title:
        ax.set_title(title)
    return fig


def _one_panel(draw: Callable[..., None], *args: object, title: str = "",
               **kwargs: object) -> Figure:
    fig = new_figure()
    ax = fig.add_subplot()
    draw(ax, *args, **kwargs)
    if title:
        ax.set_title(title)
    return fig


def bifurcation_figure(values: np.ndarray, dte: np.ndarray, *, parameter: str,
                       title: str = "") -> Figure:
    """Bifurcation diagram as one figure (Figs. 13, 21)."""
    return _one_panel(draw_bifurcation, values, dte, parameter=parameter, title=title)


def lyapunov_figure(values: np.ndarray, exponent: np.ndarray, *, parameter: str,
                    title: str = "") -> Figure:
    """Largest Lyapunov exponent against the parameter (Figs. 14, 22)."""
    return _one_panel(draw_lyapunov, values, exponent, parameter=parameter, title=title)


# --- the four-panel dynamic response (Figs. 15-20, 23-26) ------------------------------------

@dataclass(frozen=True)
class ResponseCurves:
    """What the four response panels show, already computed (dimensionless, after transient).

    ``time``/``dte``/``dte_velocity``: the recorded p and p' (the phase portrait shows all of
    it, the time history its last ``history_span`` of time, all when None); ``frequency``/
    ``amplitude``: the amplitude spectrum of p (frequency in units of the mesh frequency);
    ``section_dte``/``section_velocity``: the Poincaré section, once per forcing period.
    """

    time: np.ndarray
    dte: np.ndarray
    dte_velocity: np.ndarray
    frequency: np.ndarray
    amplitude: np.ndarray
    section_dte: np.ndarray
    section_velocity: np.ndarray
    history_span: float | None = None


PANELS: Sequence[str] = ("a", "b", "c", "d")
"""Panel letters of a response figure: time history, phase portrait, spectrum, Poincaré."""


def _draw_response_panel(ax: Axes, curves: ResponseCurves, panel: str) -> None:
    if panel == "a":
        shown = slice(None)
        if curves.history_span is not None:
            shown = curves.time >= curves.time[-1] - curves.history_span
        draw_time_history(ax, curves.time[shown], curves.dte[shown])
    elif panel == "b":
        draw_phase_portrait(ax, curves.dte, curves.dte_velocity)
    elif panel == "c":
        draw_spectrum(ax, curves.frequency, curves.amplitude)
    elif panel == "d":
        draw_poincare(ax, curves.section_dte, curves.section_velocity,
                      frame=(curves.dte, curves.dte_velocity))
    else:
        raise ValueError(f"panel {panel!r} is not one of {PANELS}")


def response_figure(curves: ResponseCurves, *, title: str = "") -> Figure:
    """The paper's four-panel response figure in one 2 x 2 figure."""
    fig = new_figure((9.0, 6.6))
    for i, panel in enumerate(PANELS):
        _draw_response_panel(fig.add_subplot(2, 2, i + 1), curves, panel)
    if title:
        fig.suptitle(title)
    return fig


def response_panel_figures(curves: ResponseCurves, *, title: str = "") -> dict[str, Figure]:
    """The four response panels as separate figures, keyed by panel letter."""
    figures = {}
    for panel in PANELS:
        fig = new_figure()
        ax = fig.add_subplot()
        _draw_response_panel(ax, curves, panel)
        if title:
            ax.set_title(f"{title}: {ax.get_title()}", fontsize="medium")
        figures[panel] = fig
    return figures


# --- condition monitoring (gear-vibration-sim monitor) ---------------------------------------

TREND_SPAN = 0.01
"""Least half-height of an indicator's trend axes (:func:`monitoring_figure`), as a share of
its level: a kurtosis of 2.0644 changing by 1.5e-5 filled its panel as a V under an offset
label "1e-5+2.0644", which read as a trend (an outside review)."""


def _trend_limits(values: np.ndarray) -> tuple[float, float] | None:
    """The y limits of a trend panel: the finite values' range with 10 % margins, widened about its
    middle to at least ±:data:`TREND_SPAN` of it (None: no finite value, or all 0).
    """
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return None
    lo, hi = float(finite.min()), float(finite.max())
    middle = 0.5 * lo + 0.5 * hi            # halves first: no overflow near the largest float
    half = max(0.6 * hi - 0.6 * lo, TREND_SPAN * abs(middle))
    top = float(np.finfo(float).max)
    return ((max(middle - half, -top), min(middle + half, top)) if half > 0 else None)


def monitoring_figure(start_s: np.ndarray, end_s: np.ndarray,
                      indicators: Mapping[str, np.ndarray], tooth: np.ndarray, tsa: np.ndarray,
                      residual: np.ndarray, *, unit: str, title: str = "") -> Figure:
    """Condition indicators against block start time (one small panel each, three per row),
    their lines broken where a block does not start at the end of the one before (a stretch
    with no block: a speed or load step, a stop), and below them the last block's TSA and
    residual signal over one revolution. The trend axes show the values as they are (no offset)
    over at least ±:data:`TREND_SPAN` of their level.

    ``end_s``: each block's end (s); ``tooth``: the abscissa of the TSA in teeth (angle ×
    teeth / 2π: tooth k meshes at k); ``unit``: the signal's channel name, for the TSA axes.
    """
    start_s, end_s = np.asarray(start_s, dtype=float), np.asarray(end_s, dtype=float)
    gaps = 1 + np.flatnonzero(start_s[1:] > end_s[:-1] + 1e-9 * np.abs(end_s[:-1]))
    rows = -(-len(indicators) // 3)
    fig = new_figure((11.0, 2.0 * rows + 4.6))
    grid = fig.add_gridspec(rows + 2, 3)
    for i, (name, values) in enumerate(indicators.items()):
        ax = fig.add_subplot(grid[i // 3, i % 3])
        series = np.asarray(values, dtype=float)
        ax.plot(np.insert(start_s, gaps, np.nan), np.insert(series, gaps, np.nan), ".-",
                lw=0.8, ms=3)
        ax.ticklabel_format(axis="y", useOffset=False)
        limits = _trend_limits(series)
        if limits is not None:
            ax.set_ylim(*limits)
        ax.set_title(name, fontsize="medium")
        ax.grid(True, lw=0.3)
        if i // 3 == rows - 1:
            ax.set_xlabel("block start (s)")
    for row, (label, signal) in enumerate((("TSA", tsa), ("residual", residual))):
        ax = fig.add_subplot(grid[rows + row, :])
        draw_curves(ax, tooth, {label: signal}, xlabel="tooth (angle × teeth / 2π)",
                    ylabel=unit, title=f"last block: {label}")
        ax.set_xlim(float(tooth[0]), float(tooth[-1]))
    if title:
        fig.suptitle(title)
    return fig


# --- spectrogram of a run whose speed changes (operating profiles) ----------------------------

PEAK_ROWS = 250
"""Most rows of bins a spectrogram draws, fewer than the pixel rows of its axes (about 360 at
:data:`DPI` in its 6.4 x 4.2 in figure): more bins than that are drawn in groups, each at its
largest amplitude (peak hold), so every group covers a pixel and a line one bin wide shows at
its level wherever it falls. Drawn bin by bin, the rasteriser kept or dropped such lines by
where they fell: the strongest line of a housing spectrum (order 114, 0 dB) drew near -50 dB,
and 400 groups in 363 pixel rows still lost one in 37 (outside reviews)."""


def peak_held(frequency: np.ndarray, amplitude: np.ndarray, groups: int = PEAK_ROWS
              ) -> tuple[np.ndarray, np.ndarray]:
    """(bin centres, amplitude (bins, ...)) in at most ``groups`` groups of consecutive bins of
    the evenly spaced ``frequency``, each its bins' largest amplitude: what a figure can show
    of more bins than it has pixels, every line at its own level.
    """
    n = len(frequency)
    if n <= groups:
        return frequency, amplitude
    group = -(-n // groups)
    padded = np.pad(amplitude, ((0, -n % group),) + ((0, 0),) * (amplitude.ndim - 1))
    held = padded.reshape(-1, group, *amplitude.shape[1:]).max(axis=1)
    step = (frequency[-1] - frequency[0]) / (n - 1)
    centres = frequency[0] + (np.arange(held.shape[0]) * group + (group - 1) / 2) * step
    return centres, held


def spectrogram_figure(time_s: np.ndarray, frequency: np.ndarray, amplitude: np.ndarray, *,
                       ylabel: str = "frequency (Hz)", title: str = "",
                       lines: Mapping[str, tuple[np.ndarray, np.ndarray]] | None = None,
                       dynamic_range_db: float = 60.0) -> Figure:
    """A spectrogram (``analysis.signals.spectrogram``) or order map (``order_spectrogram``):
    ``amplitude[i, j]`` at ``frequency[i]`` (Hz or orders: say which in ``ylabel``) and
    ``time_s[j]``, in dB relative to its largest value, the colour scale spanning
    ``dynamic_range_db``; more bins than :data:`PEAK_ROWS` drawn peak-held. ``lines``: named
    curves (time, frequency) drawn over it, e.g. the mesh frequency the speed profile predicts.
    """
    fig = new_figure((6.4, 4.2))
    ax = fig.add_subplot()
    frequency, amplitude = peak_held(np.asarray(frequency, dtype=float),
                                     np.asarray(amplitude, dtype=float))
    peak = max(float(np.max(amplitude, initial=0.0)), np.finfo(float).tiny)
    level = 20 * np.log10(np.maximum(amplitude / peak, 10 ** (-dynamic_range_db / 20)))
    mesh = ax.pcolormesh(time_s, frequency, level, shading="nearest", cmap="viridis",
                         vmin=-dynamic_range_db, vmax=0.0, rasterized=True)
    fig.colorbar(mesh, ax=ax, label="amplitude (dB re max)")
    for label, (t, f) in (lines or {}).items():
        ax.plot(t, f, "--", color="w", lw=0.8, label=label)
    if lines:
        ax.legend(fontsize="small", loc="upper left")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    return fig
