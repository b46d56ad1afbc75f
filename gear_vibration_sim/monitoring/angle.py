"""The shaft angle of every sample: from a wrapped angle channel, or from once-per-rev pulses.

Angular resampling (:mod:`~gear_vibration_sim.monitoring.tsa`) needs the *unwrapped* angle of
the monitored shaft at each vibration sample (rad, increasing with the gear's rotation). It
comes from one of two sources a run may carry:

- an angle channel wrapped to [0, 2π) (``driving_angle_rad``, ``driven_angle_rad``; tooth 0
  meshes at angle 0): :func:`unwrap_angle`;
- a once-per-revolution tachometer (``tacho_driving``, ``tacho_driven``): :func:`pulse_times`
  finds the pulses, :func:`angle_from_pulses` interpolates the angle between them by the
  interpolating cubic spline of angle against pulse time, which is exact at constant speed and
  at constant angular acceleration (computed order tracking: Fyfe & Munck, Mech. Syst. Signal
  Process. 11(2), 1997, fit a quadratic, constant acceleration, through three successive
  pulses; McFadden, Mech. Syst. Signal Process. 3(1), 1989). A straight line between pulses
  (constant speed over each revolution) bends the angle at every pulse when the speed changes:
  at 300 rpm/s a healthy gear's FM4 read 7.9 and its sideband level 0.056 against 3.0 and
  0.0008 on the true angle. The angle is 0 at the first pulse. A pulse train
  sampled at fs times each pulse only to ±1/(2 fs); :func:`smooth_pulse_times` puts the pulse
  times on the constant-speed line through their sample intervals when there is one
  (:func:`constant_speed_pulse_times`), else on a smooth curve (the shaft's inertia makes its
  speed smooth), so that this timing error does not smear the time-synchronous average.
  :func:`rotation_runs` first cuts out the revolutions of a speed step or a stop, where the
  pulses cannot show the angle.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import CubicSpline, UnivariateSpline

from gear_vibration_sim.errors import ParameterError, require_finite


def unwrap_angle(angle_rad: np.ndarray, name: str = "angle_rad") -> np.ndarray:
    """The continuous angle (rad) of a wrapped (or already unwrapped) angle series.

    ``numpy.unwrap`` removes the 2π jumps; it needs less than half a turn between two samples,
    true for any gear sampled at kHz. The result must increase at every sample (the gear turns
    one way); otherwise :class:`ParameterError` names ``name``.
    """
    angle = np.unwrap(np.asarray(angle_rad, dtype=float))
    check_increasing(angle, name)
    return angle


def check_increasing(angle_rad: np.ndarray, name: str) -> None:
    """Raise :class:`ParameterError` unless ``angle_rad`` is finite and strictly increasing."""
    if angle_rad.ndim != 1 or not np.all(np.isfinite(angle_rad)):
        raise ParameterError(name, f"array of shape {angle_rad.shape}",
                             "a finite 1-D shaft angle per sample")
    step = np.diff(angle_rad)
    if step.size and not np.all(step > 0):
        k = int(np.argmax(step <= 0)) + 1
        raise ParameterError(name, f"{angle_rad[k]:.6g} rad at sample {k} after "
                             f"{angle_rad[k - 1]:.6g} rad",
                             "an angle that increases at every sample (the gear turning one "
                             "way, less than half a turn per sample)")


PULSE_LEVEL_SHARE = 0.9
"""Share of a tachometer's samples that must lie near its low or high level (a 0/1 pulse
train: all; Gaussian noise: about 1 %)."""


def pulse_times(time_s: np.ndarray, tacho: np.ndarray, threshold: float | None = None
                ) -> np.ndarray:
    """Times (s) at which the tachometer signal rises through ``threshold``.

    ``threshold`` defaults to the middle of the signal's range; the signal must then be a
    pulse train, at least :data:`PULSE_LEVEL_SHARE` of its samples in the outer quarters of
    its range (a channel of noise mistaken for a tachometer is refused: its thousands of
    random crossings are no shaft angle). Each crossing time is linearly interpolated between
    the two samples around it (so a pulse train sampled at rate fs is timed to a fraction of
    1/fs). Returns the increasing pulse times; none if the signal is constant.
    """
    t = np.asarray(time_s, dtype=float)
    s = np.asarray(tacho, dtype=float)
    if t.shape != s.shape or t.ndim != 1:
        raise ParameterError("tacho", f"shape {s.shape}", f"one value per sample time {t.shape}")
    require_finite("tacho", s, t)
    if threshold is None:
        lo, hi = (float(np.min(s)), float(np.max(s))) if s.size else (0.0, 0.0)
        if not hi > lo:
            return np.empty(0)
        threshold = 0.5 * (lo + hi)
        share = float(np.mean(np.abs(s - threshold) >= 0.25 * (hi - lo)))
        if share < PULSE_LEVEL_SHARE:
            raise ParameterError("tacho", f"{share:.0%} of the samples near its two levels",
                                 f"a pulse train: at least {PULSE_LEVEL_SHARE:.0%} of the "
                                 "samples in the outer quarters of its range")
    below = s < threshold
    k = np.flatnonzero(below[:-1] & ~below[1:])       # s[k] < threshold <= s[k + 1]
    frac = (threshold - s[k]) / (s[k + 1] - s[k])
    return t[k] + frac * (t[k + 1] - t[k])


def angle_from_pulses(time_s: np.ndarray, pulses_s: np.ndarray, extend_samples: int = 0
                      ) -> np.ndarray:
    """Shaft angle (rad) at each sample time from once-per-revolution pulse times.

    Pulse i is at angle 2π·i; between pulses the angle follows the interpolating cubic spline
    of 2π·i against the pulse times (``scipy.interpolate.CubicSpline``, not-a-knot ends: exact
    for any angle cubic in time, so for constant speed and constant acceleration; two pulses
    give the straight line). Samples before the first or after the last pulse get NaN: their
    angle is not known without extrapolating; but ``extend_samples`` samples on either side
    (``time_s`` in increasing order) get the spline's end cubics, up to where that
    extrapolation's speed would fall to zero: a few samples, where the angle only has to keep
    increasing (the margins the angular resampling needs beyond a revolution it resamples,
    ``tsa.MARGIN_SAMPLES``, are samples of the signal it filters, not points it resamples; the
    first sample past the last pulse places the end of its last revolution, over one sample
    interval of extrapolation). Pulses whose spline turns back between them (a speed that
    changes abruptly from one revolution to the next) are refused.
    """
    pulses = np.asarray(pulses_s, dtype=float)
    if pulses.ndim != 1 or len(pulses) < 2 or not np.all(np.diff(pulses) > 0):
        raise ParameterError("tachometer pulses", f"{len(pulses)} pulses",
                             "at least 2 pulses at increasing times")
    t = np.asarray(time_s, dtype=float)
    spline = CubicSpline(pulses, 2 * math.pi * np.arange(len(pulses)))
    inside = (t >= pulses[0]) & (t <= pulses[-1])
    speed = spline(t[inside], 1)
    if speed.size and not np.all(speed > 0):
        at = float(t[inside][np.argmax(speed <= 0)])
        raise ParameterError("tachometer pulses", f"an angle through them that turns back at "
                             f"{at:.6g} s", "pulses whose interpolated angle increases (a "
                             "speed that changes smoothly from one revolution to the next)")
    known = inside.copy()
    if extend_samples > 0 and speed.size:
        k = np.flatnonzero(inside)
        for side in (np.arange(k[0] - 1, max(k[0] - 1 - extend_samples, -1), -1),
                     np.arange(k[-1] + 1, min(k[-1] + 1 + extend_samples, t.size))):
            known[side[np.cumprod(spline(t[side], 1) > 0).astype(bool)]] = True
    return np.where(known, spline(t), np.nan)


STEP_TOLERANCE_SAMPLES = 1.0
"""Largest defect (sample intervals) of a pulse against the quintic through the six pulses
around it that :func:`rotation_runs` takes for smooth rotation, beyond the pulses' own timing
error. Measured at the defaults (25.6 kHz, exact pulse times; driving / driven gear): a constant
speed or acceleration 1e-11 samples; the default sine profile (1500 +- 100 rpm over 1 s) 0.004 /
0.067; a 1500 -> 3000 rpm ramp over 3 s 0.15 / 0.27 where it starts and ends; steps of a
``steps`` profile 1500 -> 1470 rpm (2 %) 1.6 / 9.9, -> 1200 rpm 22 / 120, -> 600 rpm 500 /
2000; a ramp 1500 -> 100 rpm over 1 s 5100 / 1600 where it ends (100 rpm turns once in 0.6 s,
over which the deceleration stops)."""

_WINDOW = 7
"""Pulses of a defect's check: the pulse and the six whose quintic it is checked against."""


def rotation_runs(pulses_s: np.ndarray, interval_s: float, resolution_s: float = 0.0,
                  jitter_s: float = 0.0) -> list[slice]:
    """The runs of consecutive pulses between which the shaft turns smoothly: the revolutions
    of a speed step or a stop, where no interpolation through once-per-revolution pulses can
    know the angle, cut out.

    :func:`angle_from_pulses` interpolates a cubic spline through the pulses, whose error
    falls with the speed's smoothness over a revolution. Pulse i's *defect* is its time's
    distance from where the quintic of angle against time through pulses i ± 1, i ± 2, i ± 3
    reaches 2π·i (the Lagrange quintic's angle error there over the speed): 0 for any angle
    quintic in time, so at any constant speed or acceleration; f⁽⁶⁾h⁶/20 for a smooth angle f
    at a revolution time h (for a sine speed of angular frequency Ω, 0.3 Ω²h² times the
    cubic's defect through i ± 1, i ± 2: 0.05 at the default sine profile, where the cubic
    spline is exact to 0.2 samples), whereas a speed step (a ``steps`` profile, a drive that
    trips) or an acceleration that changes within a slow revolution stays about as large as
    the spline's error there (1.6 samples for a 2 % step, where the spline is 3.6 samples
    off). Pulses whose defect exceeds :data:`STEP_TOLERANCE_SAMPLES` sample intervals
    (``interval_s``) plus the bound of their own timing error are flagged: timed to within
    ``resolution_s`` (s), half the sum of the defect's sensitivities to each pulse (1 and the
    quintic's weights: 1.6 at constant speed); Gaussian jitter ``jitter_s`` (s), 5 standard
    deviations of its defect (√(1 + Σ weight²) jitter: 1.52). A step inside one revolution
    flags pulses whose quintics all span it; the flagged pulses are taken in order, each
    narrowing the revolutions the ones before it all span, and those are cut when the next
    one spans none of them (the revolution of the step, or a few around it when fewer pulses
    are flagged). A run's first and last three pulses are not checked (a quintic from one
    side overstates smooth motion twentyfold), so a run of at most six pulses left between
    cuts, none of its pulses checked, is dropped, and two steps a few revolutions apart can
    leave one within three pulses of a cut (the runs of a recording whose configuration
    holds them are cut there again, ``operating``). Returns the slices of ``pulses_s`` left,
    each of at least 2 pulses, in time order.
    """
    t = np.asarray(pulses_s, dtype=float)
    cuts = _cuts(t, (interval_s, resolution_s, jitter_s))
    runs, first = [], 0
    for lo, hi in cuts:                  # pulses first .. lo, then revolutions lo .. hi cut
        runs.append(slice(first, lo + 1))
        first = hi + 1
    runs.append(slice(first, t.size))
    return [r for r in runs if r.stop - r.start >= (_WINDOW if cuts else 2)]


def _cuts(t: np.ndarray, timing: tuple[float, float, float]) -> list[tuple[int, int]]:
    """The revolutions (lo, hi: pulse lo to hi + 1, in time order, apart) :func:`rotation_runs`
    cuts in the pulses ``t`` (``timing``: their sample interval, resolution and jitter, s).
    """
    reach = _WINDOW // 2
    i = np.arange(reach, t.size - reach)
    nodes = i[:, None] + np.array([o for o in range(-reach, reach + 1) if o])
    x = t[nodes]
    weights = np.ones_like(x)                  # Lagrange basis of each node at t_i
    for j in range(_WINDOW - 1):
        for m in range(_WINDOW - 1):
            if m != j:
                weights[:, j] *= (t[i] - x[:, m]) / (x[:, j] - x[:, m])
    revolution_s = (t[i + reach] - t[i - reach]) / (_WINDOW - 1)
    defect_s = revolution_s * np.sum(weights * (nodes - i[:, None]), axis=1)
    interval_s, resolution_s, jitter_s = timing
    tolerance_s = (STEP_TOLERANCE_SAMPLES * interval_s
                   + 0.5 * (1 + np.sum(np.abs(weights), axis=1)) * resolution_s
                   + 5 * np.sqrt(1 + np.sum(weights ** 2, axis=1)) * jitter_s)
    cuts: list[tuple[int, int]] = []
    for k in i[np.abs(defect_s) > tolerance_s]:
        lo, hi = int(k) - reach, int(k) + reach - 1      # the revolutions its quintic spans
        if cuts and max(lo, cuts[-1][0]) <= min(hi, cuts[-1][1]):
            cuts[-1] = (max(lo, cuts[-1][0]), min(hi, cuts[-1][1]))
        else:
            cuts.append((lo, hi))
    return cuts


def constant_speed_pulse_times(pulses_s: np.ndarray, resolution_s: float,
                               jitter_s: float = 0.0) -> np.ndarray | None:
    """Pulse times (s) on the straight line (constant speed) that the timed pulses allow, or
    None if no line does.

    A pulse of a channel sampled every ``resolution_s`` is timed by :func:`pulse_times` to
    within ±resolution/2: a 0/1 pulse first high at sample k has its edge in (k − 1, k], its
    interpolated crossing at k − 1/2. With d_i the distance of the line from pulse i's interval,
    the line minimises Σ d_i² (then, as a tie-break, the distance from the crossings) and is
    accepted if Σ d_i² ≤ n·``jitter_s``² (the pulses' own Gaussian timing jitter; 0: the line
    must pass through every interval, to round-off). Semismooth Newton iteration on the two
    line coefficients (Hintermüller, Ito & Kunisch, SIAM J. Optim. 13(3), 2002).

    Why intervals: at a whole number of samples per revolution (1200 rpm at 25.6 kHz: 1280)
    every edge has the same sub-sample position, so the crossings' error is the same in every
    revolution rather than noise that averages out, and where an edge falls on a sample,
    round-off in the shaft angle puts it one sample late in some revolutions: steps of one
    sample, which a smoothing spline through the crossings follows as speed changes (NA4 of a
    cracked gear 6.8, 4.5, 5.5 in consecutive blocks on the tachometer, 8.01 on the true
    angle). The intervals of pulses on both sides of such steps pin the line exactly.
    """
    pulses = np.asarray(pulses_s, dtype=float)
    n = len(pulses)
    if n < 2:
        return None
    t = (pulses - pulses[0]) / resolution_s          # samples from the first pulse
    x = np.column_stack((np.ones(n), np.arange(n, dtype=float)))
    side = np.zeros(n)                              # -1, 0, 1: below, in, above the interval
    for _ in range(n + 10):
        weight = np.abs(side) + _CENTRING
        target = t + 0.5 * side
        coef = np.linalg.solve(x.T @ (weight[:, None] * x), x.T @ (weight * target))
        u = x @ coef - t
        keep = (side != 0) & (side * u > 0.5 - _SLACK)    # round-off must not flip a pulse
        now = np.where(keep, side, np.where(np.abs(u) > 0.5 + _SLACK, np.sign(u), 0.0))
        if np.array_equal(now, side):
            excess = float(np.sum(np.maximum(0.0, np.abs(u) - 0.5) ** 2))
            if excess <= n * ((jitter_s / resolution_s) ** 2 + _SLACK ** 2):
                return pulses + resolution_s * u
            return None
        side = now
    return None


_CENTRING = 1e-12
"""Weight of the distance from the interpolated crossings against the distance from the
intervals: a tie-break among lines through every interval (at a whole number of samples per
revolution with no step, all lines of the right slope and an offset within a sample)."""

_SLACK = 1e-7
"""Round-off (samples) allowed at an interval's end: a pulse on its interval's end (an edge on a
sample) neither enters nor leaves the active set on round-off."""


def smooth_pulse_times(pulses_s: np.ndarray, resolution_s: float, jitter_s: float = 0.0
                       ) -> np.ndarray:
    """Pulse times (s) freed of their sampling error: on the constant-speed line through their
    intervals when there is one (:func:`constant_speed_pulse_times`), else on a cubic smoothing
    spline of time against revolution number.

    Each pulse of a sampled tachometer channel is timed to within one sample interval
    ``resolution_s`` (a uniform error, standard deviation resolution/√12, when the pulses'
    sub-sample positions vary), plus their jitter ``jitter_s`` (s, standard deviation); a
    revolution's duration then carries that error twice, enough to smear a time-synchronous
    average at the housing's kHz resonances. The spline (``scipy.interpolate.UnivariateSpline``,
    k = 3) is the smoothest curve whose residual sum of squares is
    n·(resolution²/12 + jitter²): the timing noise is removed, a smooth speed change (a run-up)
    kept. Fewer than 4 pulses are returned as they are. ``resolution_s`` 0: pulses timed
    exactly (their edges interpolated between samples), so only the jitter is smoothed: on the
    least-squares line when its residual sum of squares is within the jitter's (n + 3 sqrt(2n))
    jitter², the chi-square bound of n Gaussian errors, else on the smoothing spline of budget
    n jitter²; without jitter the pulses as they are.
    """
    if not (math.isfinite(resolution_s) and resolution_s >= 0):
        raise ParameterError("resolution_s", resolution_s, "a sample interval (s) >= 0")
    if not (math.isfinite(jitter_s) and jitter_s >= 0):
        raise ParameterError("tacho_jitter_s", jitter_s, "a timing jitter >= 0 (s)")
    pulses = np.asarray(pulses_s, dtype=float)
    if len(pulses) < 4 or resolution_s == jitter_s == 0:
        return pulses
    if resolution_s == 0:
        n, turns = len(pulses), np.arange(len(pulses), dtype=float)
        fitted = np.polyval(np.polyfit(turns, pulses, 1), turns)
        if np.sum((pulses - fitted) ** 2) <= (n + 3 * math.sqrt(2 * n)) * jitter_s ** 2:
            return np.asarray(fitted)
        return np.asarray(UnivariateSpline(turns, pulses, k=3, s=n * jitter_s ** 2)(turns))
    line = constant_speed_pulse_times(pulses, resolution_s, jitter_s)
    if line is not None:
        return line
    turns = np.arange(len(pulses), dtype=float)
    spline = UnivariateSpline(turns, pulses, k=3,
                              s=len(pulses) * (resolution_s ** 2 / 12 + jitter_s ** 2))
    return np.asarray(spline(turns))
