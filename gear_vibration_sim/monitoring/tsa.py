"""Angular resampling, time-synchronous average (TSA), its regular, residual and difference parts.

**Angular resampling** (computed order tracking; Fyfe & Munck, Mech. Syst. Signal Process.
11(2), 1997): the signal, sampled evenly in time, is interpolated at ``points`` evenly spaced
angles per revolution of the chosen gear, so that every revolution has the same samples at the
same tooth positions whatever the speed. The time of each angle point is found on the angle
of the samples (linear between two samples), the signal there by band-limited interpolation
(:func:`interpolate`: the samples upsampled :data:`UPSAMPLING` times by a Kaiser-window
low-pass, ``scipy.signal.resample_poly``, then the interpolating quintic B-spline of the
upsampled series, ``scipy.ndimage.map_coordinates``). A cubic spline of the samples alone
loses 6 % of a tone at 0.33 fs and 14 % at 0.39 fs and leaves the rest as content that depends
on where the angle points fall between samples, which a TSA keeps as a spurious residual;
band-limited interpolation is exact to 3e-5 up to :data:`PASSBAND` fs. Revolution r covers the
angles [2πr, 2π(r + 1)), so index 0 of a revolution is angle 0 of the gear (tooth 0 meshing).

**TSA** (Braun, Acustica 32, 1975; McFadden, Mech. Syst. Signal Process. 1(2), 1987): the
mean of N resampled revolutions. A component synchronous with the gear (every integer order)
passes unchanged; a component at a non-integer order f is multiplied by the comb-filter gain
|sin(Nπf) / (N sin(πf))|, whose mean square over f is 1/N: non-synchronous vibration and
noise are suppressed by ~1/√N in amplitude.

**Separation of the TSA** (one revolution of M points, so FFT bin k is shaft order k of the
gear; Z teeth, so the gear-mesh orders are kZ), as in Zakrajsek, Townsend & Decker, NASA
TM-105950 (1993), and Lebold et al., Proc. 54th MFPT (2000), which this module follows:

- *regular signal*: the regular meshing components: the mesh harmonics kZ (k = 1, 2, ...,
  every one below the angular Nyquist order M/2) and the shaft orders 1..``shaft_orders``
  (default :data:`SHAFT_ORDERS`: unbalance, misalignment, eccentricity). This is what
  Zakrajsek removes to form the residual, and the ``r`` of the energy ratio (Swansson 1980;
  Lebold 2000). The first-order sidebands are in neither the regular nor the difference
  signal, so the two do not add up to the TSA.
- *residual signal*: TSA − mean − regular. Keeps the sidebands of the mesh harmonics: the
  signal of NA4 (Zakrajsek 1993).
- *difference signal*: residual − the first-order sidebands kZ ± 1 of every mesh harmonic,
  i.e. the TSA with the shaft orders, the mesh harmonics and their first-order sidebands
  removed: the signal of FM4 and M6A (Stewart 1977; Zakrajsek 1993; Martin 1989).

Components are removed exactly by zeroing their FFT bins (they sit on bins by construction),
the Nyquist order's bin M/2 included (a mesh harmonic or sideband there, as for 16 teeth on
1024 points, would otherwise stay in the residual and the difference). What is left of an
absent component is the FFT's round-off, ~1e-16 of the TSA; a part (or an amplitude) within
:func:`round_off_floor` of the TSA's peak is set to exactly zero, so that the indicators of a pure
mesh tone's difference signal are NaN, not the moments of round-off (``indicators`` treats a
signal's deviation from its mean the same way: a constant 0.1 read kurtosis 1.75 and FM4 2.36,
an outside review). The floor is the FFTs' and the mean's round-off, not the resampling's
(docs/monitoring.md, "The indicators": a tone resampled between samples, or far into a run, keeps
a residue above it).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import map_coordinates
from scipy.signal import firwin, kaiser_beta, resample_poly

from gear_vibration_sim.analysis.signals import one_sided_amplitude
from gear_vibration_sim.errors import ParameterError

SHAFT_ORDERS = 3
"""Shaft orders 1..SHAFT_ORDERS counted as regular components (removed from the residual)."""


UPSAMPLING = 4
"""Upsampling factor of :func:`interpolate` before its quintic spline (which then sees a tone at
0.45 fs as 0.11 of its rate, where its error is ~1e-5; 8 times with a cubic spline is as exact
and costs twice as much)."""
HALF_LENGTH_SAMPLES = 32
"""Half-length of the upsampling low-pass in samples of the signal: the samples one
interpolated value depends on on each side, so a block needs this many beyond each end."""
PASSBAND = 0.45
"""Band (fraction of the sample rate) over which :func:`interpolate` is exact to 3e-5: the
low-pass's transition runs from 0.45 fs to the first image at 0.55 fs, 100 dB down beyond."""
SPLINE_ORDER = 5
"""Order of the interpolating B-spline of the upsampled series (its end effect decays by 0.43
per upsampled sample: below 1e-11 after :data:`SPLINE_MARGIN_SAMPLES` samples of the signal)."""
SPLINE_MARGIN_SAMPLES = 8
"""Samples of the signal (32 upsampled) over which the spline's end effect decays."""
MARGIN_SAMPLES = HALF_LENGTH_SAMPLES + SPLINE_MARGIN_SAMPLES
"""Samples :func:`resample_revolutions` needs beyond each end of the revolutions it resamples:
the low-pass's half-length and the spline's decay (:func:`interpolate`)."""
STOPBAND_DB = 100.0
"""Attenuation of the upsampling low-pass's images (Kaiser window, ``scipy.signal.kaiser_beta``)."""


@functools.cache
def _upsampling_filter() -> np.ndarray:
    """FIR taps of the upsampling low-pass (cut-off at the signal's Nyquist frequency), each of
    its :data:`UPSAMPLING` polyphase branches scaled to a DC gain of exactly 1: the window's
    branches differ by up to 1.7e-6, which left a DC offset mu as an error of ~1.7e-6 mu that
    depends on where a point falls between samples (a spurious residual of a displacement
    channel, whose static deflection dwarfs its vibration).
    """
    taps = firwin(2 * HALF_LENGTH_SAMPLES * UPSAMPLING + 1, 1.0 / UPSAMPLING,
                  window=("kaiser", kaiser_beta(STOPBAND_DB)))
    for branch in range(UPSAMPLING):     # resample_poly multiplies the taps by UPSAMPLING
        taps[branch::UPSAMPLING] /= UPSAMPLING * taps[branch::UPSAMPLING].sum()
    return taps


def interpolate(x: np.ndarray, index: np.ndarray) -> np.ndarray:
    """Band-limited values of the evenly spaced samples ``x`` at fractional sample indices
    ``index`` (module docstring). Values within :data:`HALF_LENGTH_SAMPLES` of either end of
    ``x`` see zeros beyond it: keep that many samples beyond the indices wanted.
    """
    upsampled = resample_poly(np.asarray(x, dtype=float), UPSAMPLING, 1,
                              window=_upsampling_filter())
    return map_coordinates(upsampled, (UPSAMPLING * np.asarray(index, dtype=float))[None, :],
                           order=SPLINE_ORDER, mode="nearest")


POINTS_TOLERANCE = 1e-3
"""Relative excess of the samples per revolution over a power of two that still gives that
power of two in :func:`points_per_revolution`. A speed measured from the samples is off by
round-off (1500 rpm at 25.6 kHz, 1024 samples per revolution exactly, measures
1024.0000000000034 on the model's angle, 1200 rpm 1280.000000004), more when measured on
tachometer pulses; a grid 0.1 % coarser than the samples folds only the top 0.1 % of the band
below Nyquist, which the acquisition's anti-alias filter has emptied."""


def points_per_revolution(samples_per_revolution: float, teeth: int = 0) -> int:
    """Angle points per revolution for a gear of ``teeth`` teeth turning at
    ``samples_per_revolution`` time samples per revolution: the power of two at or above the
    samples per revolution (so resampling never lowers the sampling rate: no aliasing of the
    mesh harmonics), a relative :data:`POINTS_TOLERANCE` above a power of two counting as on it,
    and at least 16 and more than 2 (teeth + 1), so that the mesh order and its upper sideband
    resolve (:func:`check_resolution`; below that rate the indicators are those of an
    interpolated signal); at most :data:`MAX_POINTS`. The one rule of the node's monitor and of
    ``monitor``.
    """
    if not (math.isfinite(samples_per_revolution) and samples_per_revolution > 0):
        raise ParameterError("samples_per_revolution", samples_per_revolution,
                             "a positive, finite number")
    needed = max(samples_per_revolution / (1 + POINTS_TOLERANCE), 2 * (teeth + 1) + 1, 16)
    return max(min(1 << math.ceil(math.log2(needed)), MAX_POINTS),
               1 << math.ceil(math.log2(2 * (teeth + 1) + 1)))


MAX_POINTS = 1 << 16
"""Most angle points per revolution (0.5 MB a revolution): a gear slower than a revolution in
2.56 s at 25.6 kHz (23 rpm) gets this grid, which folds its orders above 32768 (frequencies
above 12.8 kHz at 23 rpm, above 550 Hz at 1 rpm), not a grid of millions of points per
revolution (a run dipping to 1 rpm asked for 2^21). A block's cost grows with its points:
a speed profile that dips to 23 rpm for a moment sets them for the whole run (10
revolutions of 2^16 points: 0.04 s a block against 0.002 at 1024)."""


def known_runs(angle_rad: np.ndarray) -> list[slice]:
    """The maximal runs of consecutive finite values of an angle series (NaN: not known, as
    between the runs of smooth rotation a tachometer gives, ``angle.rotation_runs``), each of
    at least 2 samples.
    """
    known = np.concatenate(([False], np.isfinite(np.asarray(angle_rad, dtype=float)), [False]))
    edges = np.flatnonzero(known[1:] != known[:-1]).reshape(-1, 2)
    return [slice(int(a), int(b)) for a, b in edges if b - a >= 2]


def revolution_samples(angle_rad: np.ndarray) -> tuple[float, float]:
    """(fewest, most) time samples of a whole revolution of an angle series, wrapped or not: of
    its shortest and longest whole revolution counted from the first sample of each run of
    known angle (:func:`known_runs`; fractional, interpolated at the revolution boundaries),
    the run's fastest and slowest; a run with fewer than two revolution boundaries counts 2π
    over its median step.
    """
    angle = np.asarray(angle_rad, dtype=float)
    runs = known_runs(angle)
    if not runs:
        raise ParameterError("angle_rad", f"{angle.size} samples, "
                             f"{int(np.isfinite(angle).sum())} known",
                             "at least 2 consecutive samples of known angle")
    fewest, most = math.inf, 0.0
    for run in runs:
        step = np.mod(np.diff(angle[run]), 2 * math.pi)
        turns = np.concatenate(([0.0], np.cumsum(step))) / (2 * math.pi)
        boundaries = np.arange(0, math.floor(turns[-1]) + 1)
        if boundaries.size < 2:
            lengths = np.array([2 * math.pi / float(np.median(step))])
        else:
            lengths = np.diff(np.interp(boundaries, turns, np.arange(turns.size, dtype=float)))
        fewest, most = min(fewest, float(lengths.min())), max(most, float(lengths.max()))
    return fewest, most


def samples_per_revolution(angle_rad: np.ndarray) -> float:
    """Time samples per revolution of an angle series, wrapped or not, at its slowest (the most
    of :func:`revolution_samples`), so that :func:`points_per_revolution` of it folds no
    content at any speed of the run.
    """
    return revolution_samples(angle_rad)[1]


@dataclass(frozen=True)
class Revolutions:
    """Whole revolutions of a signal resampled on the shaft angle."""

    signal: np.ndarray
    """(revolutions, points): revolution i at the angles 2π(first_revolution + i + j/points)."""
    time_s: np.ndarray
    """(revolutions · points + 1,): the time (s) of each angle point, and of the end angle."""
    first_revolution: int
    """Index r of the first revolution (its angle 0 is 2πr on the unwrapped shaft angle)."""

    @property
    def start_s(self) -> float:
        """Time of the block's first sample (s)."""
        return float(self.time_s[0])

    @property
    def end_s(self) -> float:
        """Time of the block's last sample (s)."""
        return float(self.time_s[-1])


def complete_revolutions(angle_rad: np.ndarray) -> tuple[int, int]:
    """(first, count): the whole revolutions [2πr, 2π(r+1)) that an increasing angle covers."""
    turns = np.asarray(angle_rad, dtype=float)[[0, -1]] / (2 * math.pi)
    first = math.ceil(turns[0] - 1e-12)
    return first, max(0, math.floor(turns[1] + 1e-12) - first)


def resample_revolutions(time_s: np.ndarray, x: np.ndarray, angle_rad: np.ndarray,
                         points: int, first: int, count: int) -> Revolutions:
    """Revolutions ``first`` .. ``first + count - 1`` of ``x`` at ``points`` angles each.

    ``time_s``, ``x``, ``angle_rad`` (unwrapped, increasing; see :mod:`.angle`): one value per
    sample, samples evenly spaced in time. The samples must cover the angles 2π·first to
    2π(first + count) and :data:`MARGIN_SAMPLES` beyond each end, which keep the interpolation
    exact there (:func:`interpolate`); :func:`complete_revolutions` of the angles without
    that margin gives the revolutions that have it.
    """
    angle = np.asarray(angle_rad, dtype=float)
    lo, hi = 2 * math.pi * first, 2 * math.pi * (first + count)
    inner = angle[MARGIN_SAMPLES:len(angle) - MARGIN_SAMPLES]
    if count < 1 or inner.size < 2 or inner[0] > lo + 1e-9 or inner[-1] < hi - 1e-9:
        raise ParameterError("revolutions", f"{first}..{first + count - 1}",
                             f"whole revolutions inside the samples' angles "
                             f"{angle[0]:.6g}..{angle[-1]:.6g} rad with {MARGIN_SAMPLES} "
                             "samples beyond each end")
    grid = lo + (2 * math.pi / points) * np.arange(count * points + 1)
    index = np.interp(grid, angle, np.arange(len(angle), dtype=float))
    values = interpolate(x, index[:-1])
    times = np.interp(index, np.arange(len(angle), dtype=float), np.asarray(time_s, float))
    return Revolutions(values.reshape(count, points), times, first)


def synchronous_average(revolutions: Revolutions) -> np.ndarray:
    """The TSA: mean over the revolutions, (points,)."""
    return revolutions.signal.mean(axis=0)


@dataclass(frozen=True)
class Components:
    """A TSA separated into regular, residual and difference signals (module docstring)."""

    tsa: np.ndarray
    regular: np.ndarray
    residual: np.ndarray
    difference: np.ndarray
    teeth: int
    order_amplitudes: np.ndarray
    """Peak amplitude of every order 0 ... points // 2 of the TSA (signal unit; parts of
    round-off size 0)."""
    shaft_orders: int
    """The shaft orders 1 ... shaft_orders the regular signal holds."""

    @property
    def mesh_amplitudes(self) -> np.ndarray:
        """Peak amplitude of the mesh harmonics kZ, k = 1, 2, ... (signal unit)."""
        return self.order_amplitudes[self.teeth::self.teeth]

    @property
    def sideband_amplitudes(self) -> tuple[float, float]:
        """Peak amplitudes of the orders Z − 1 and Z + 1 (first-order sidebands of the GMF)."""
        return (float(self.order_amplitudes[self.teeth - 1]),
                float(self.order_amplitudes[self.teeth + 1]))


def check_resolution(points: int, teeth: int) -> None:
    """Raise :class:`ParameterError` unless ``points`` per revolution resolve the mesh order
    ``teeth`` and its upper sideband below the Nyquist order points/2.
    """
    if int(teeth) != teeth or teeth < 1:
        raise ParameterError("teeth", teeth, "a whole number of teeth >= 1")
    if not points > 2 * (teeth + 1):
        raise ParameterError("points_per_revolution", points,
                             f"more than 2 (teeth + 1) = {2 * (teeth + 1)}: a sample rate high "
                             "enough for the gear's mesh frequency and its sidebands")


ROUND_OFF_ULPS = 32.0
"""A separated part (an amplitude, a deviation from the mean) within ``ROUND_OFF_ULPS ·
log2(M) · ε`` of the peak |x| of the M values it came from is zero, ε the double's machine
epsilon: the FFT's and the pairwise mean's round-off grow as log2(M) ulps, a part takes up to
three FFTs and its largest sample is ~4 times their rms (a 73-tooth difference signal's
round-off reached 2.5e-14 of the peak), so this is 7e-14 of the peak at 1024 points (module
docstring; a 1e-9 tone on a DC of 1e4, 7e-10 here, is kept: a floor of 1e-12 of the peak,
1e-8, took it for round-off)."""


def round_off_floor(x: np.ndarray) -> float:
    """The largest size of a round-off part of ``x`` (:data:`ROUND_OFF_ULPS`), its unit."""
    x = np.asarray(x, dtype=float)
    peak = float(np.max(np.abs(x), initial=0.0))
    return ROUND_OFF_ULPS * math.log2(max(x.size, 2)) * float(np.finfo(float).eps) * peak


def _exact_zero(x: np.ndarray, floor: float) -> np.ndarray:
    """``x`` (zero-mean), or zeros where its peak is within ``floor`` (round-off)."""
    return x if np.max(np.abs(x)) > floor else np.zeros_like(x)


def separate(tsa: np.ndarray, teeth: int, shaft_orders: int = SHAFT_ORDERS) -> Components:
    """Regular, residual and difference signals of a TSA of one revolution of a gear of
    ``teeth`` teeth (definitions and references in the module docstring).
    """
    tsa = np.asarray(tsa, dtype=float)
    points = len(tsa)
    check_resolution(points, teeth)
    if int(shaft_orders) != shaft_orders or shaft_orders < 0:
        raise ParameterError("shaft_orders", shaft_orders, "a whole number >= 0")
    if not teeth > shaft_orders + 1:
        raise ParameterError("teeth", teeth, f"more than shaft_orders + 1 = {shaft_orders + 1}: "
                             f"the lower sideband Z − 1 would be taken for a shaft order")
    spectrum = np.fft.rfft(tsa)
    order = np.arange(len(spectrum))
    harmonic = order > 0                  # every bin of the rfft, the Nyquist order's included
    mesh = harmonic & (order % teeth == 0)
    regular = mesh | (harmonic & (order <= shaft_orders))
    # kZ ± 1, a mesh order's above the Nyquist order included (27 × 19 − 1 = 512 on 1024)
    sidebands = (harmonic & ~regular & ((((order - 1) % teeth == 0) & (order > teeth))
                                        | ((order + 1) % teeth == 0)))
    floor = round_off_floor(tsa)
    mean = spectrum[0].real / points
    regular_signal = _exact_zero(np.fft.irfft(np.where(regular, spectrum, 0), n=points), floor)
    residual = _exact_zero(tsa - mean - regular_signal, floor)
    difference = _exact_zero(
        residual - np.fft.irfft(np.where(sidebands, spectrum, 0), n=points), floor)
    amplitude = one_sided_amplitude(spectrum, points, points)
    amplitude[amplitude <= floor] = 0.0
    return Components(tsa, regular_signal, residual, difference, int(teeth), amplitude,
                      int(shaft_orders))
