"""Tests of gear_vibration_sim.plots: the figures show the data they are given, PNGs are valid."""

import struct
import subprocess
import sys

import numpy as np
import pytest

from gear_vibration_sim import plots

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def png_size(path):
    """(width, height) from a PNG's IHDR chunk; fails if the file is not a PNG."""
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def curves(n_section=50):
    tau = np.linspace(0.0, 100.0, 2001)
    p = 1.1 + 0.05 * np.sin(tau)
    dp = 0.05 * np.cos(tau)
    freq = np.linspace(0.0, 5.0, 101)
    amp = np.exp(-((freq - 1.0) / 0.05) ** 2)
    return plots.ResponseCurves(time=tau, dte=p, dte_velocity=dp, frequency=freq, amplitude=amp,
                                section_dte=np.full(n_section, 1.1),
                                section_velocity=np.linspace(0, 1, n_section))


def test_response_figure_has_four_panels_with_the_data():
    c = curves()
    fig = plots.response_figure(c, title="w_m = 1.0")
    axes = fig.get_axes()
    assert len(axes) == 4
    assert [ax.get_title() for ax in axes] == ["time history", "phase portrait",
                                               "amplitude spectrum",
                                               "Poincaré section (50 points)"]
    np.testing.assert_array_equal(axes[0].lines[0].get_ydata(), c.dte)
    np.testing.assert_array_equal(axes[1].lines[0].get_xdata(), c.dte)
    np.testing.assert_array_equal(axes[1].lines[0].get_ydata(), c.dte_velocity)
    np.testing.assert_array_equal(axes[2].lines[0].get_ydata(), c.amplitude)
    # the Poincaré section is drawn as markers only, one per point
    line = axes[3].lines[0]
    assert line.get_linestyle() == "None" and len(line.get_xdata()) == 50
    assert fig.get_suptitle() == "w_m = 1.0"


def test_response_panel_figures_are_one_panel_each():
    figs = plots.response_panel_figures(curves(7), title="Fig. 15")
    assert sorted(figs) == list(plots.PANELS)
    for letter, fig in figs.items():
        assert len(fig.get_axes()) == 1, letter
    assert figs["d"].get_axes()[0].get_title() == "Fig. 15: Poincaré section (7 points)"


def test_lyapunov_figure_marks_zero_in_red():
    values = np.linspace(0.5, 2.0, 20)
    lle = np.sin(values)
    ax = plots.lyapunov_figure(values, lle, parameter="w_m").get_axes()[0]
    data, zero = ax.lines
    np.testing.assert_array_equal(data.get_ydata(), lle)
    assert zero.get_color() == "r" and set(zero.get_ydata()) == {0.0}


def test_bifurcation_figure_plots_every_point():
    values = np.repeat(np.linspace(0.5, 2.0, 30), 10)
    dte = np.random.default_rng(1).normal(size=values.size)
    ax = plots.bifurcation_figure(values, dte, parameter="w_m").get_axes()[0]
    np.testing.assert_array_equal(ax.lines[0].get_xdata(), values)
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), dte)
    assert ax.get_xlabel() == "w_m"


def test_curves_figure_legend_and_limits():
    x = np.linspace(0, 1, 11)
    fig = plots.curves_figure(x, {"D = 0": x, "D = 1.2": 2 * x}, xlabel="mesh phase",
                              ylabel="k (N/m)", xlim=(0.2, 0.4))
    ax = fig.get_axes()[0]
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["D = 0", "D = 1.2"]
    assert ax.get_xlim() == (0.2, 0.4)
    # one curve: no legend
    assert plots.curves_figure(x, {"k": x}, xlabel="", ylabel="").get_axes()[0].get_legend() \
        is None


def test_saved_png_is_valid_with_the_panel_size(tmp_path):
    x = np.linspace(0, 1, 50)
    path = plots.save(plots.curves_figure(x, {"z": x ** 2}, xlabel="x", ylabel="z"),
                      tmp_path / "a.png")
    w, h = png_size(path)
    assert (w, h) == (round(plots.PANEL_SIZE[0] * plots.DPI),
                      round(plots.PANEL_SIZE[1] * plots.DPI))
    assert path.stat().st_size < 200_000


def test_surface_figure_is_3d(tmp_path):
    x = np.linspace(0, 1, 30)
    z = np.outer(np.sin(3 * x), np.cos(2 * x))
    fig = plots.surface_figure(x, x, z, unit="µm")
    ax = fig.get_axes()[0]
    assert ax.name == "3d" and ax.get_zlabel() == "z (µm)"
    png_size(plots.save(fig, tmp_path / "s.png"))


def test_unknown_panel_is_refused():
    with pytest.raises(ValueError, match="panel"):
        plots._draw_response_panel(None, curves(), "e")


def test_plots_does_not_use_pyplot():
    """Headless and state-free: importing and drawing must not pull in pyplot."""
    code = ("import sys, numpy as np; from gear_vibration_sim import plots;"
            "plots.curves_figure(np.arange(3), {'a': np.arange(3)}, xlabel='', ylabel='');"
            "print('matplotlib.pyplot' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_time_history_shows_the_end_of_the_record_and_section_the_orbit_frame():
    c = curves()
    short = plots.ResponseCurves(**{**c.__dict__, "history_span": 10.0})
    axes = plots.response_figure(short).get_axes()
    t = axes[0].lines[0].get_xdata()
    assert t[0] >= c.time[-1] - 10.0 and t[-1] == c.time[-1]
    np.testing.assert_array_equal(axes[1].lines[0].get_xdata(), c.dte)   # the whole record
    # the section (here all at p = 1.1) is framed by the portrait's extent, not by itself
    lo, hi = axes[3].get_xlim()
    assert lo < c.dte.min() and hi > c.dte.max()


def test_spectrogram_figure_shows_the_levels_and_the_lines(tmp_path):
    time = np.linspace(0.0, 2.0, 9)
    freq = np.linspace(0.0, 100.0, 11)
    amp = np.ones((11, 9)) * 1e-6
    amp[5, :] = 2.0
    amp[6, 4] = 0.2                      # -20 dB re max
    fig = plots.spectrogram_figure(time, freq, amp, ylabel="order", title="run-up",
                                   lines={"mesh": (time, np.full(9, 50.0))})
    ax, bar = fig.get_axes()
    levels = ax.collections[0].get_array().reshape(11, 9)
    assert levels[5, 0] == 0.0 and levels[6, 4] == pytest.approx(-20.0)
    assert levels.min() == -60.0          # floored at the dynamic range
    assert ax.get_ylabel() == "order" and ax.get_title() == "run-up"
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), 50.0)
    assert bar.get_ylabel() == "amplitude (dB re max)"
    png_size(plots.save(fig, tmp_path / "spectrogram.png"))


def test_a_spectrogram_of_many_bins_holds_each_groups_peak():
    """4097 bins drawn in at most PEAK_ROWS rows: a line one bin wide shows at its own level
    wherever it falls (the strongest line of a housing spectrum drew near -50 dB)."""
    time = np.linspace(0.0, 1.0, 5)
    freq = np.arange(4097) * 2.5
    amp = np.full((4097, 5), 1e-6)
    amp[1140, :] = 14.2                  # the strongest, alone in its bin
    amp[1710, :] = 14.2 * 10 ** (-8 / 20)
    fig = plots.spectrogram_figure(time, freq, amp)
    mesh = fig.get_axes()[0].collections[0]
    levels = mesh.get_array().reshape(-1, 5)
    assert levels.shape[0] <= plots.PEAK_ROWS
    rows = np.flatnonzero(levels[:, 0] > -60.0)
    assert len(rows) == 2 and levels[rows[0], 0] == 0.0
    assert levels[rows[1], 0] == pytest.approx(-8.0)
    edges = mesh.get_coordinates()[:, 0, 1]          # the rows' bounds in frequency
    assert edges[rows[0]] <= 1140 * 2.5 <= edges[rows[0] + 1]
    assert edges[rows[1]] <= 1710 * 2.5 <= edges[rows[1] + 1]


def test_a_one_bin_line_is_drawn_bright_wherever_it_falls():
    """Rendered as saved: a 0 dB line one bin wide among 4097 shows in the image at the colour
    scale's top (viridis' yellow) at every bin tried (with 400 groups in 363 pixel rows one
    group in 37 covered no pixel, an outside review)."""
    time = np.linspace(0.0, 1.0, 5)
    freq = np.arange(4097) * 2.5
    for line in range(1000, 1400, 7):
        amp = np.full((4097, 5), 1e-6)
        amp[line, :] = 1.0
        fig = plots.spectrogram_figure(time, freq, amp)
        fig.canvas.draw()
        image = np.asarray(fig.canvas.buffer_rgba())[..., :3].astype(int)
        box = fig.get_axes()[0].get_window_extent()
        column = image[int(image.shape[0] - box.y1):int(image.shape[0] - box.y0),
                       int((box.x0 + box.x1) / 2)]
        assert np.any(np.abs(column - [253, 231, 37]).sum(axis=1) < 40), line


def test_the_monitoring_figure_breaks_its_lines_where_no_block_is():
    """Blocks 0-0.4 and 0.4-0.8 s, then none until 1.6 s (a cut speed step): the indicator
    lines join the first two and break before the third, as the CSV rows say."""
    start, end = np.array([0.0, 0.4, 1.6, 2.0]), np.array([0.4, 0.8, 2.0, 2.4])
    tooth = np.arange(64) / 64 * 19
    fig = plots.monitoring_figure(start, end, {"fm4": np.array([3.0, 3.1, 2.9, 3.0])}, tooth,
                                  np.sin(tooth), np.cos(tooth), unit="m/s²")
    (line,) = fig.axes[0].get_lines()
    x, y = (np.asarray(a, dtype=float) for a in line.get_data())
    np.testing.assert_array_equal(np.isnan(x), [False, False, True, False, False])
    np.testing.assert_array_equal(y[~np.isnan(y)], [3.0, 3.1, 2.9, 3.0])


def test_a_flat_indicator_draws_flat():
    """A kurtosis of 2.0644 moving by 1.5e-5 (an outside review's plot): its axes span at least
    ±1 % of the level with no offset label, so the line sits flat in the middle; a varying one
    keeps its own range (NaN blocks ignored)."""
    start = np.arange(4) * 0.4
    flat = 2.0644 + np.array([0.0, 1.5e-5, -0.5e-5, 1e-5])
    fm4 = np.array([3.0, np.nan, 5.0, 7.0])
    tooth = np.arange(64) / 64 * 19
    fig = plots.monitoring_figure(start, start + 0.4, {"kurtosis": flat, "fm4": fm4}, tooth,
                                  np.sin(tooth), np.cos(tooth), unit="m/s²")
    fig.canvas.draw()
    kurtosis, growing = fig.axes[0], fig.axes[1]
    lo, hi = kurtosis.get_ylim()
    assert hi - lo >= 0.02 * 2.0644 and lo < flat.min() and hi > flat.max()
    assert abs((lo + hi) / 2 - flat.mean()) < 1e-5                 # the line in the middle
    assert kurtosis.yaxis.get_major_formatter().get_offset() == ""
    lo, hi = growing.get_ylim()
    assert lo < 3.0 and hi > 7.0 and hi - lo < 6.0
    # near the largest float the limits stay finite (their sum and difference overflowed)
    for huge in ([1e308, 1.5e308], [-1e308, 1e308], [1.7e308, 1.79e308]):
        lo, hi = plots._trend_limits(np.array(huge))
        assert np.isfinite(lo) and np.isfinite(hi) and lo < min(huge) and hi >= max(huge)
