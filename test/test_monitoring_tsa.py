"""monitoring.angle and monitoring.tsa: shaft angle, angular resampling, TSA, separation.

References: the analytic angle-domain signal at varying speed, the TSA's comb-filter gain
|sin(Nπf) / (N sin(πf))| (McFadden 1987) and its mean square 1/N, and components placed on
known orders.
"""

import math

import numpy as np
import pytest

from gear_vibration_sim.errors import ParameterError
from gear_vibration_sim.monitoring.angle import (
    angle_from_pulses,
    pulse_times,
    rotation_runs,
    unwrap_angle,
)
from gear_vibration_sim.monitoring.synthetic import tacho_signal
from gear_vibration_sim.monitoring.tsa import (
    POINTS_TOLERANCE,
    check_resolution,
    complete_revolutions,
    known_runs,
    points_per_revolution,
    resample_revolutions,
    revolution_samples,
    samples_per_revolution,
    separate,
    synchronous_average,
)

FS = 25600.0


def ramp(duration_s=1.0, f0=30.0, f1=60.0):
    """Times and the unwrapped angle of a shaft speeding up linearly from f0 to f1 Hz."""
    t = np.arange(int(duration_s * FS)) / FS
    rate = (f1 - f0) / duration_s
    return t, 2 * math.pi * (f0 * t + 0.5 * rate * t ** 2), (f0, rate)


def test_unwrap_restores_the_continuous_angle_and_refuses_a_reversal():
    _, theta, _ = ramp()
    np.testing.assert_allclose(unwrap_angle(np.mod(theta, 2 * math.pi)), theta, atol=1e-9)
    with pytest.raises(ParameterError, match="driving_angle_rad"):
        unwrap_angle(theta[::-1], "driving_angle_rad")


def test_resampling_at_varying_speed_recovers_the_angle_domain_signal_and_its_times():
    t, theta, (f0, rate) = ramp()
    teeth = 17
    x = np.cos(teeth * theta) + 0.5 * np.cos(2 * teeth * theta + 0.3)
    first, count = complete_revolutions(theta)
    assert (first, count) == (0, 44)          # 30 Hz -> 60 Hz in 1 s: 45 revolutions
    revs = resample_revolutions(t, x, theta, 1024, first + 1, count - 1)
    phi = 2 * math.pi * np.arange(1024) / 1024
    expected = np.cos(teeth * phi) + 0.5 * np.cos(2 * teeth * phi + 0.3)
    assert revs.signal.shape == (43, 1024)
    np.testing.assert_allclose(revs.signal, np.broadcast_to(expected, (43, 1024)), atol=2e-3)
    # time of angle 2πr solves f0 t + rate t²/2 = r
    r = np.arange(1, 45)
    t_r = (-f0 + np.sqrt(f0 ** 2 + 2 * rate * r)) / rate
    np.testing.assert_allclose(revs.time_s[::1024], t_r, atol=1e-7)


@pytest.mark.parametrize("order", [20.3, 20.5, 21.77])
def test_tsa_is_the_comb_filter_for_a_non_synchronous_tone(order):
    n = 8
    t = np.arange(int(0.25 * FS)) / FS
    theta = 2 * math.pi * 40.0 * (t - 40 / FS)      # revolution 0 from sample 40: the margin
    revs = resample_revolutions(t, np.cos(order * theta), theta, 1024, 0, n)
    phi = 2 * math.pi * np.arange(1024) / 1024
    # (1/N) Σ_r cos(f(φ + 2πr)) = Re[e^{ifφ} (1/N) Σ_r e^{i2πfr}]
    expected = np.real(np.exp(1j * order * phi) * np.exp(2j * math.pi * order * np.arange(n))
                       .mean())
    np.testing.assert_allclose(synchronous_average(revs), expected, atol=2e-3)
    gain = abs(math.sin(n * math.pi * order) / (n * math.sin(math.pi * order)))
    assert np.std(synchronous_average(revs)) == pytest.approx(gain / math.sqrt(2), abs=0.02)


def test_tsa_suppresses_non_synchronous_tones_and_noise_by_one_over_root_n():
    n = 16
    t = np.arange(int(n / 40.0 * FS) + 128) / FS
    theta = 2 * math.pi * 40.0 * (t - 64 / FS)       # revolution 0 from sample 64: the margin
    offsets = (np.arange(40) + 0.5) / 40
    power = [np.var(synchronous_average(resample_revolutions(
        t, np.cos((25 + u) * theta), theta, 1024, 0, n))) / 0.5 for u in offsets]
    assert math.sqrt(np.mean(power)) == pytest.approx(1 / math.sqrt(n), rel=0.05)
    noise = np.random.default_rng(1).normal(0.0, 1.0, t.shape)
    # 640 points per revolution at 40 Hz fall on the samples: no interpolation smoothing
    tsa = synchronous_average(resample_revolutions(t, noise, theta, 640, 0, n))
    assert np.std(tsa) == pytest.approx(1 / math.sqrt(n), rel=0.1)


def test_separation_puts_each_known_order_in_its_signal():
    teeth, points = 20, 1024
    phi = 2 * math.pi * np.arange(points) / points
    c = lambda order, amp, ph=0.0: amp * np.cos(order * phi + ph)   # noqa: E731
    shaft = c(1, 0.3, 0.2) + c(3, 0.1)
    mesh = c(teeth, 1.0, 0.5) + c(2 * teeth, 0.4)
    sidebands = c(teeth - 1, 0.1) + c(teeth + 1, 0.05, 1.0) + c(2 * teeth + 1, 0.07)
    other = c(7, 0.2) + c(4, 0.15)
    tsa = 5.0 + shaft + mesh + sidebands + other
    parts = separate(tsa, teeth)
    np.testing.assert_allclose(parts.regular, shaft + mesh, atol=1e-12)
    np.testing.assert_allclose(parts.residual, sidebands + other, atol=1e-12)
    np.testing.assert_allclose(parts.difference, other, atol=1e-12)
    np.testing.assert_allclose(parts.mesh_amplitudes[:3], [1.0, 0.4, 0.0], atol=1e-12)
    assert len(parts.mesh_amplitudes) == (points // 2 - 1) // teeth
    np.testing.assert_allclose(parts.sideband_amplitudes, (0.1, 0.05), atol=1e-12)
    np.testing.assert_allclose(5.0 + parts.regular + parts.residual, tsa, atol=1e-12)


def test_resolution_and_coverage_are_checked():
    with pytest.raises(ParameterError, match="points_per_revolution"):
        separate(np.zeros(64), 31)
    with pytest.raises(ParameterError, match="teeth"):
        separate(np.zeros(64), 0)
    # 4 teeth: the lower sideband, order 3, would be removed as a shaft order (an outside
    # review: the residual lost it while sideband_level counted it)
    with pytest.raises(ParameterError, match="shaft order"):
        separate(np.zeros(64), 4)
    separate(np.zeros(64), 4, shaft_orders=2)
    for bad in (-2, 1.5):           # a negative order wrapped to the Nyquist bin, an outside review
        with pytest.raises(ParameterError, match="shaft_orders"):
            separate(np.zeros(64), 4, shaft_orders=bad)
    t = np.arange(1000) / FS
    theta = 2 * math.pi * 50.0 * t              # 1.95 revolutions
    with pytest.raises(ParameterError, match="revolutions"):
        resample_revolutions(t, t, theta, 256, 0, 2)


def test_resampling_is_band_limited_up_to_the_passband_wherever_the_points_fall():
    """At 2400 rpm (640 samples per revolution onto 1024 points) mesh harmonics up to 0.45 fs
    come through the TSA with their amplitude and leave no residual (a cubic spline of the
    samples alone gave 0.857 of a tone at 0.386 fs and a residual of 13 % of its rms)."""
    shaft_hz, teeth = 40.0, 19
    t = np.arange(int(0.6 * FS)) / FS
    for phase in (0.0, 0.37 * 2 * math.pi / 640):          # on and between samples
        theta = 2 * math.pi * shaft_hz * t + phase
        for k in (1, 5, 9, 13, 15):                        # 0.030 ... 0.445 fs
            x = np.cos(k * teeth * theta)
            first, count = complete_revolutions(theta[40:-40])
            revs = resample_revolutions(t, x, theta, 1024, first, count)
            parts = separate(synchronous_average(revs), teeth)
            assert parts.mesh_amplitudes[k - 1] == pytest.approx(1.0, abs=5e-5)
            assert np.std(parts.residual) < 5e-5


def test_a_constant_comes_through_the_interpolation_exactly_wherever_the_points_fall():
    """Each polyphase branch of the upsampling low-pass has a DC gain of 1 (the Kaiser window's
    differed by up to 1.7e-6: a displacement's static offset of 100 left 1.7e-4 that varied
    from point to point)."""
    from gear_vibration_sim.monitoring.tsa import interpolate

    index = 50 + np.random.default_rng(2).uniform(0, 100, 1000)
    np.testing.assert_allclose(interpolate(np.full(200, 100.0), index), 100.0, rtol=1e-12)


def test_samples_per_revolution_are_those_of_the_slowest_revolution():
    """Points chosen for the median speed would fold a run-up's slowest revolutions (1000 ->
    2000 rpm: 1536 samples per revolution at the start onto 1024 points)."""
    t, theta, (f0, _) = ramp(duration_s=3.0, f0=1000 / 60, f1=2000 / 60)
    slowest = samples_per_revolution(np.mod(theta, 2 * math.pi))
    assert FS / 17.0 < slowest < FS / f0          # the first revolution, from 16.7 Hz
    assert points_per_revolution(slowest) == 2048


def test_points_per_revolution_never_lowers_the_rate():
    assert points_per_revolution(512) == 512
    assert points_per_revolution(513) == 1024
    assert points_per_revolution(3.0) == 16
    assert points_per_revolution(1.5e6) == 1 << 16         # a revolution per minute: capped
    t = np.arange(4096) / FS
    theta = 2 * math.pi * 25.0 * t
    assert samples_per_revolution(np.mod(theta, 2 * math.pi)) == pytest.approx(1024)


def test_points_per_revolution_is_robust_to_the_round_off_of_a_measured_speed():
    """1500 rpm at 25.6 kHz is 1024 samples per revolution; measured on the wrapped angle it is
    1024 plus round-off, which must not double the grid (2048 points: NA4 of Gaussian noise
    3.4-3.6 instead of ~2.9, the node's, which takes the exact 1024 from its configuration)."""
    t = np.arange(25600) / FS
    for shaft_hz, points in ((25.0, 1024), (20.0, 2048), (50.0, 512)):
        measured = samples_per_revolution(np.mod(2 * math.pi * shaft_hz * t, 2 * math.pi))
        assert measured != FS / shaft_hz            # round-off, either side
        assert points_per_revolution(measured) == points_per_revolution(FS / shaft_hz) == points
    assert points_per_revolution(1024 * (1 + 0.5 * POINTS_TOLERANCE)) == 1024
    assert points_per_revolution(1024 * (1 + 2 * POINTS_TOLERANCE)) == 2048


def test_points_per_revolution_resolves_the_mesh_order_and_its_sideband():
    """At most a few samples per tooth, the grid still holds the order teeth + 1 below its
    Nyquist order (check_resolution accepts it)."""
    for teeth in (19, 31, 100):
        points = points_per_revolution(2.0 * teeth, teeth)
        check_resolution(points, teeth)
        assert points // 2 <= 2 * (teeth + 1)       # the smallest power of two that does


def test_pulses_give_the_angle_to_within_a_sample_at_constant_speed():
    t = np.arange(int(0.5 * FS)) / FS
    f = 37.3
    theta = 2 * math.pi * f * t + 1.0
    pulses = pulse_times(t, tacho_signal(theta))
    true = (np.arange(1, 19) - 1.0 / (2 * math.pi)) / f   # angle 2πr
    assert len(pulses) == 18
    np.testing.assert_allclose(pulses, true, atol=1 / FS)
    angle = angle_from_pulses(t, pulses)
    inside = np.isfinite(angle)
    assert not inside[0] and not inside[-1]
    np.testing.assert_allclose(angle[inside], theta[inside] - 2 * math.pi,
                               atol=2 * math.pi * f / FS)
    with pytest.raises(ParameterError, match="pulses"):
        angle_from_pulses(t, pulses[:1])
    with pytest.raises(ParameterError, match="turns back"):
        angle_from_pulses(t, np.array([0.0, 0.1, 0.2, 0.201, 0.3]))
    tacho = tacho_signal(theta)
    tacho[100] = math.nan
    with pytest.raises(ParameterError, match=r"'tacho'.*1 non-finite samples"):
        pulse_times(t, tacho)


def test_a_channel_that_is_no_pulse_train_is_refused_as_a_tachometer():
    """Noise given as the tachometer (its crossings are no shaft angle, and fitting a spline
    through thousands of them took minutes) is refused naming it; a pulse train with noise on
    both levels is still read."""
    t = np.arange(int(0.5 * FS)) / FS
    rng = np.random.default_rng(3)
    with pytest.raises(ParameterError, match=r"tacho.*outer quarters"):
        pulse_times(t, rng.normal(size=t.size))
    noisy = tacho_signal(2 * math.pi * 37.3 * t) + 0.02 * rng.normal(size=t.size)
    assert len(pulse_times(t, noisy)) == 18


def test_smoothed_pulse_times_remove_the_sampling_error_and_keep_a_run_up():
    """Pulses of a shaft speeding up 20 → 30 rev/s, each timed to the next sample of 25.6 kHz
    (a uniform error of up to one interval): the smoothing spline's times are within half
    of the raw error of the exact ones."""
    from gear_vibration_sim.monitoring.angle import smooth_pulse_times

    fs, a, f0 = 25600.0, 5.0, 20.0                    # rev/s², rev/s
    turns = np.arange(60)
    exact = (-f0 + np.sqrt(f0 ** 2 + 2 * a * turns)) / a   # f0 t + a t²/2 = turn
    sampled = np.ceil(exact * fs) / fs
    smoothed = smooth_pulse_times(sampled, 1 / fs)
    raw = np.std(sampled - exact - np.mean(sampled - exact))
    err = np.std(smoothed - exact - np.mean(smoothed - exact))
    assert raw > 0.25 / fs and err < raw / 2
    np.testing.assert_array_equal(smooth_pulse_times(sampled[:3], 1 / fs), sampled[:3])


def test_pulses_a_whole_number_of_samples_apart_give_the_exact_period():
    """1024 samples per revolution, every edge exactly on a sample, and round-off putting it
    one sample late in some revolutions: the interpolated crossings step by a sample (a
    spline through them makes speed changes of them), the line through their intervals has
    the exact period; with Gaussian jitter (0.13 sample) still to 1e-3 sample. A run-up has no
    such line and keeps the smoothing spline."""
    from gear_vibration_sim.monitoring.angle import constant_speed_pulse_times, smooth_pulse_times

    rng = np.random.default_rng(1)
    exact = 100 + 1024.0 * np.arange(40)                    # samples
    first_high = exact + (rng.random(40) < 0.3)             # an edge on a sample, late or not
    timed = first_high - 0.5                                # pulse_times of a 0/1 pulse
    assert set(np.diff(timed)) == {1023.0, 1024.0, 1025.0}
    np.testing.assert_allclose(np.diff(smooth_pulse_times(timed / FS, 1 / FS)) * FS, 1024.0,
                               atol=1e-6)
    np.testing.assert_allclose(smooth_pulse_times(timed / FS, 1 / FS) * FS, exact, atol=1e-6)
    jittered = exact + 0.13 * rng.standard_normal(40)
    timed = np.ceil(jittered) - 0.5
    smoothed = smooth_pulse_times(timed / FS, 1 / FS, jitter_s=0.13 / FS) * FS
    np.testing.assert_allclose(np.diff(smoothed), 1024.0, atol=1e-3)
    turns = np.arange(60)
    run_up = (-20 + np.sqrt(20 ** 2 + 2 * 5 * turns)) / 5 * FS
    assert constant_speed_pulse_times(np.ceil(run_up) - 0.5, 1.0) is None


def step_pulses(f0_hz, f1_hz, step_s, count):
    """Pulse times (s) of a shaft at f0 Hz that steps to f1 Hz at step_s (angle 0 at t = 0)."""
    turns = np.arange(1, count + 1, dtype=float)
    at_step = f0_hz * step_s
    return np.where(turns <= at_step, turns / f0_hz, step_s + (turns - at_step) / f1_hz)


def test_rotation_runs_cut_out_a_speed_step_and_keep_any_constant_acceleration():
    """A constant acceleration is a quadratic angle, which the quintic through six pulses
    reproduces: no pulse is cut however fast the speed changes per revolution (60 -> 660 rpm
    over 6 revolutions), nor a sine speed (25 +- 10 Hz over 1 s: 3.9 samples off the cubic
    through four pulses, 0.14 off the quintic); a step in speed inside revolution k (pulse k to
    k + 1) is cut out, that revolution alone, and the runs on either side are kept whole; a
    2 % step too, with at most the two revolutions on either side."""
    f0, rate = 1.0, 10.0                           # Hz, Hz/s: 1 -> 11 Hz in 1 s
    t = (-f0 + np.sqrt(f0 ** 2 + 2 * rate * np.arange(7))) / rate
    assert rotation_runs(t, 1 / FS) == [slice(0, 7)]
    fine = np.arange(int(4 * FS)) / FS
    sine = 2 * math.pi * (25.0 * fine + 10.0 / (2 * math.pi) * (1 - np.cos(2 * math.pi * fine)))
    pulses = np.interp(2 * math.pi * np.arange(1, 99), sine, fine)
    assert rotation_runs(pulses, 1 / FS) == [slice(0, 98)]
    for f1, spread in ((10.0, 0), (24.5, 2)):
        pulses = step_pulses(25.0, f1, 1.01, 60)   # the step in the revolution from 1.00 s
        k = int(np.searchsorted(pulses, 1.01)) - 1     # pulse k before the step, k + 1 after
        first, second = rotation_runs(pulses, 1 / FS)
        assert k - spread <= first.stop - 1 <= k < k + 1 <= second.start <= k + 1 + spread
        assert first.start == 0 and second.stop == len(pulses)


def test_rotation_runs_keep_pulses_within_their_own_timing_error():
    """Pulses timed only to a sample (each within half a sample interval) and pulses with
    Gaussian jitter are smooth rotation within the bound of the defect that error gives (1.6
    of the resolution, reached by errors of alternating sign; 5 standard deviations of the
    jitter's); told no timing error, both are cut."""
    rng = np.random.default_rng(3)
    exact = (np.arange(2000) + 0.37) / 24.83        # a revolution of 1031 samples
    timed = exact + 0.49 / FS * (-1.0) ** np.arange(2000)       # defect 1.57 samples
    assert rotation_runs(timed, 1 / FS, resolution_s=1 / FS) == [slice(0, 2000)]
    assert rotation_runs(timed, 1 / FS) == []
    crossing = np.ceil(exact * FS) / FS - 0.5 / FS  # the crossing of a 0/1 pulse
    assert rotation_runs(crossing, 1 / FS, resolution_s=1 / FS) == [slice(0, 2000)]
    jittered = exact + rng.normal(0.0, 2e-5, exact.size)       # 0.51 samples
    assert rotation_runs(jittered, 1 / FS, jitter_s=2e-5) == [slice(0, 2000)]
    assert len(rotation_runs(jittered, 1 / FS)) > 1
    assert rotation_runs(exact, 1 / FS) == [slice(0, 2000)]


def test_known_runs_and_revolution_samples_measure_each_run_apart():
    """NaN separates runs of known angle; the samples per revolution are those of each run,
    the gap not counted as a revolution."""
    angle = np.concatenate((np.arange(3000) * 2 * math.pi / 1000, [np.nan] * 500,
                            50.0 + np.arange(4000) * 2 * math.pi / 2000, [np.nan], [1.0]))
    assert known_runs(angle) == [slice(0, 3000), slice(3500, 7500)]
    fewest, most = revolution_samples(angle)
    assert fewest == pytest.approx(1000) and most == pytest.approx(2000)
    with pytest.raises(ParameterError, match="angle_rad"):
        revolution_samples(np.array([np.nan, 1.0, np.nan]))


def test_rotation_runs_keep_a_smooth_speed_next_to_a_cut():
    """A sine speed (25 +- 1.67 Hz over 0.5 s) that steps by 4 % at 1.9 s: the step's
    revolutions are cut, no run holds the step, and the sine on either side is kept (an end
    check by a one-sided quintic, tried first, overstated the sine twentyfold and cut every
    pulse of the run, an outside review); the plain sine is kept whole."""
    fine = np.arange(int(4 * FS)) / FS
    base = 2 * math.pi * (25.0 * fine + 1.67 * 0.5 / (2 * math.pi)
                          * (1 - np.cos(2 * math.pi * fine / 0.5)))
    stepped = base + np.where(fine > 1.9, 2 * math.pi * 0.04 * 25.0 * (fine - 1.9), 0.0)
    for angle, runs_left, kept in ((base, 1, 98), (stepped, 2, 98)):
        pulses = np.interp(2 * math.pi * np.arange(1, 1 + int(angle[-1] / (2 * math.pi))),
                           angle, fine)
        runs = rotation_runs(pulses, 1 / FS)
        assert len(runs) == runs_left and sum(r.stop - r.start for r in runs) >= kept
        for run in runs if runs_left == 2 else []:
            assert not pulses[run][0] < 1.9 < pulses[run][-1]
