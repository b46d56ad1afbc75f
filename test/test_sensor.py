"""The sensor chain against independent references.

- Housing: a force tone through the discrete chain, amplitude and phase after the transients,
  against the analytic modal accelerance Σ g (−ω²)/(ω_m² − ω² + 2iζω_mω) (at each resonance
  and away from them), alone (1 step per sample: no filter) and with the anti-alias filter
  (times its response from scipy.signal.sosfreqz); the compiled filter loop against
  scipy.signal.sosfilt.
- Anti-alias: tones between the output Nyquist frequency and fs_int/2 come out (folded)
  attenuated by at least the stop-band figure.
- Noise: Welch PSD in a band without tones = the density² within 10 %.
- ADC: the step is full scale / 2^bits exactly; clipping counted.
- Tachometer: pulse times at constant speed (spacing 60/rpm) and on a speed ramp against the
  analytic crossing instants; jitter statistics.
- Every output is the same to round-off whatever the chunking.
"""

import itertools
import math
from array import array

import numba
import numpy as np
import pytest
from scipy import signal

from gear_vibration_sim import params, sensor
from gear_vibration_sim.errors import ParameterError
from gear_vibration_sim.sensor import SensorChain, SensorConfig

QUIET = {"accelerometer_noise_density": 0.0, "adc_bits": 0}


def make(**changes):
    return SensorChain.from_config({**QUIET, **changes})


def tone(config, f_hz, n, bearing=1, amplitude=1.0):
    """(2, n·steps) forces: a cosine of f_hz on one bearing at the internal rate."""
    i = np.arange(n * config.internal_steps_per_sample)
    forces = np.zeros((2, i.size))
    forces[bearing - 1] = amplitude * np.cos(2 * np.pi * f_hz * i / config.internal_rate_hz)
    return forces


def still(n):
    return np.full((2, n), 0.5)     # shafts at rest, away from angle 0


def phasor(y, f_hz, fs, k0=0):
    """Complex amplitude C of y ≈ Re(C exp(iωt)) at t = (k0 + k)/fs (least squares)."""
    w = 2 * np.pi * f_hz * (k0 + np.arange(y.size)) / fs
    (a, b), *_ = np.linalg.lstsq(np.column_stack([np.cos(w), np.sin(w)]), y, rcond=None)
    return a - 1j * b


def steady_response(chain, f_hz, bearing=1, seconds=0.4, tail=0.1):
    """Complex output per newton of a force tone, fitted over the last ``tail`` seconds."""
    c = chain.config
    n = int(seconds * c.sample_rate_hz)
    y = chain.process(tone(c, f_hz, n, bearing), still(n))["housing_acceleration_m_s2"]
    m = int(tail * c.sample_rate_hz)
    return phasor(y[-m:], f_hz, c.sample_rate_hz, n - m)


# --- housing ---------------------------------------------------------------------------------

def modal_scale(f_hz, c, bearing):
    """Σ_m |g_m (−ω²)/(ω_m² − ω² + 2iζ_mω_mω)|: the size of the terms the accelerance sums."""
    w, wm = 2 * np.pi * f_hz, 2 * np.pi * np.array(c.housing_mode_frequencies_hz)
    g = np.array(c.housing_mode_gains if bearing == 1 else c.housing_mode_gains_driven)
    zeta = np.array(c.housing_mode_damping_ratios)
    return np.sum(np.abs(g * w**2 / (wm**2 - w**2 + 2j * zeta * wm * w)))


@pytest.mark.parametrize("bearing", [1, 2])
def test_housing_tone_matches_the_modal_accelerance_at_and_off_resonance(bearing):
    # 1 step per sample: no anti-alias filter, the housing stage alone at fs_int
    unfiltered = make(sample_rate_hz=102400.0, internal_steps_per_sample=1)
    c = unfiltered.config
    assert unfiltered.anti_alias_sos.shape == (0, 6)
    for f in c.housing_mode_frequencies_hz:      # prewarped bilinear: exact at resonance
        got = steady_response(make(sample_rate_hz=102400.0, internal_steps_per_sample=1), f,
                              bearing)
        want = complex(sensor.housing_accelerance(f, c, bearing))
        assert abs(got / want - 1) < 1e-3, (f, got, want)
    # elsewhere the frequency warping (ω² − ω_m²)T²/12 leaves < 0.6 % of the modal terms
    for f in (300.0, 2000.0, 3300.0, 7000.0, 15000.0, 40000.0):
        got = steady_response(make(sample_rate_hz=102400.0, internal_steps_per_sample=1), f,
                              bearing)
        want = complex(sensor.housing_accelerance(f, c, bearing))
        assert abs(got - want) < 6e-3 * modal_scale(f, c, bearing), (f, got, want)


def test_resonance_height_is_gain_over_twice_damping():
    # one mode alone: |A(f_m)| = g/(2ζ), phase 180° - 90° (accelerance leads displacement)
    chain = make(sample_rate_hz=102400.0, internal_steps_per_sample=1,
                 housing_mode_frequencies_hz=[2000.0], housing_mode_damping_ratios=[0.02],
                 housing_mode_gains=[0.05], housing_mode_gains_driven=[0.0])
    got = steady_response(chain, 2000.0)
    assert abs(got) == pytest.approx(0.05 / 0.04, rel=1e-6)
    assert np.angle(got) == pytest.approx(np.pi / 2, abs=1e-6)


@pytest.mark.parametrize("f", [300.0, 1350.0, 4200.0, 9000.0])
def test_chain_tone_is_accelerance_times_anti_alias_response(f):
    chain = make()
    c = chain.config
    _, h = signal.sosfreqz(chain.anti_alias_sos, worN=[f], fs=c.internal_rate_hz)
    want = complex(sensor.housing_accelerance(f, c)) * h[0]
    assert abs(steady_response(chain, f) - want) < 6e-3 * modal_scale(f, c, 1) * abs(h[0])


def test_anti_alias_passband_ripple_and_stop_band_edge():
    c = SensorConfig.from_config({})
    sos = sensor.anti_alias_sections(c)
    fs = c.sample_rate_hz
    _, h = signal.sosfreqz(sos, worN=np.linspace(0, 0.4 * fs, 200), fs=c.internal_rate_hz)
    assert np.all(np.abs(20 * np.log10(np.abs(h))) <= sensor.ANTI_ALIAS_RIPPLE_DB + 1e-9)
    _, h = signal.sosfreqz(sos, worN=np.linspace(fs / 2, c.internal_rate_hz / 2, 2000),
                           fs=c.internal_rate_hz)
    assert np.all(20 * np.log10(np.abs(h)) <= -sensor.ANTI_ALIAS_STOPBAND_DB + 1e-6)


def test_compiled_filter_loop_equals_scipy_sosfilt():
    chain = make()
    c = chain.config
    n, steps = 3000, c.internal_steps_per_sample
    forces = np.random.default_rng(1).normal(0.0, 100.0, (2, n * steps))
    forces += np.array([[-3e3], [3e3]])             # static loads
    got = chain.process(forces, still(n))["housing_acceleration_m_s2"]
    total = 0.0
    for sos, g in zip(chain.mode_sos, np.column_stack([c.housing_mode_gains,
                                                       c.housing_mode_gains_driven]),
                      strict=True):
        u = g @ forces
        total = total + signal.sosfilt(sos[None], u, zi=signal.sosfilt_zi(sos[None]) * u[0])[0]
    want = signal.sosfilt(chain.anti_alias_sos, total)[::steps]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.max(np.abs(want)))


def test_a_start_under_static_load_does_not_ring():
    chain = make()
    n = 2000
    forces = np.tile([[-3500.0], [3500.0]], n * chain.config.internal_steps_per_sample)
    y = chain.process(forces, still(n))["housing_acceleration_m_s2"]
    assert np.max(np.abs(y)) < 1e-9


# --- anti-alias --------------------------------------------------------------------------------

@pytest.mark.parametrize("ratio", [0.55, 0.8, 1.2, 1.9])
def test_tone_above_the_output_nyquist_is_attenuated_by_the_stop_band(ratio):
    chain = make()
    c = chain.config
    fs = c.sample_rate_hz
    f = ratio * fs
    alias = abs(f - round(f / fs) * fs)
    # the tone folds to `alias`; its size against the housing's response at f
    n = int(0.4 * fs)
    y = chain.process(tone(c, f, n), still(n))["housing_acceleration_m_s2"]
    folded = abs(phasor(y[-int(0.1 * fs):], alias, fs, n - int(0.1 * fs)))
    housing = abs(sensor.housing_accelerance(f, c))
    attenuation_db = -20 * math.log10(folded / housing)
    assert attenuation_db >= sensor.ANTI_ALIAS_STOPBAND_DB
    _, h = signal.sosfreqz(chain.anti_alias_sos, worN=[f], fs=c.internal_rate_hz)
    assert folded / housing == pytest.approx(abs(h[0]), rel=0.02)


# --- noise -------------------------------------------------------------------------------------

def test_noise_floor_has_the_set_density_in_a_band_free_of_tones():
    density = 4e-5
    chain = SensorChain.from_config({"accelerometer_noise_density": density, "adc_bits": 0})
    c = chain.config
    fs, n = c.sample_rate_hz, 2**18
    y = chain.process(tone(c, 1350.0, n, amplitude=0.01), still(n))[
        "housing_acceleration_m_s2"]
    f, psd = signal.welch(y, fs=fs, nperseg=4096)
    band = (f > 5000) & (f < 9500)
    assert np.mean(psd[band]) == pytest.approx(density**2, rel=0.10)
    assert np.max(psd[(f > 1300) & (f < 1400)]) > 100 * density**2   # the tone is there


def test_noise_of_a_sample_does_not_depend_on_where_the_chain_started():
    cfg = {"accelerometer_noise_density": 1e-3, "adc_bits": 0, "noise_seed": 7}
    n, k0 = 5000, 1234
    zero = np.zeros((2, n * 4))
    whole = SensorChain.from_config(cfg).process(zero, still(n))["housing_acceleration_m_s2"]
    late = SensorChain.from_config(cfg, start_sample=k0).process(
        zero[:, : (n - k0) * 4], still(n - k0))["housing_acceleration_m_s2"]
    np.testing.assert_array_equal(whole[k0:], late)
    other = SensorChain.from_config({**cfg, "noise_seed": 8}).process(zero, still(n))[
        "housing_acceleration_m_s2"]
    assert np.corrcoef(whole, other)[0, 1] < 0.1



def test_noise_draws_have_one_compiled_type_within_and_across_blocks():
    """A draw within a block (a view), one across blocks (a copy) and no noise pass the kernel
    the same numba type, so a stream compiles ``_chunk`` once (a writable copy was a second
    variant, compiled mid-stream).
    """
    stream = sensor._BlockNormal(seed=3, stream=0)
    within = stream.draw(10, 100)
    across = stream.draw(sensor.NOISE_BLOCK - 50, 100)
    np.testing.assert_array_equal(across[:50], stream.draw(sensor.NOISE_BLOCK - 50, 50))
    assert {numba.typeof(a) for a in (within, across, sensor._NONE)} == {
        numba.typeof(within)}

# --- ADC ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("bits, full", [(4, 10.0), (12, 980.665), (24, 100.0)])
def test_adc_step_is_full_scale_over_two_to_the_bits(bits, full):
    c = SensorConfig.from_config({"adc_bits": bits, "adc_full_scale_m_s2": full})
    step = c.adc_step_m_s2
    assert step == full / 2**bits
    x = np.linspace(-0.45 * full, 0.45 * full, 200001)
    q, clipped = sensor.quantise(x, step, bits)
    assert clipped == 0
    codes = q / step
    np.testing.assert_allclose(codes, np.rint(codes), rtol=0, atol=1e-6)   # step multiples
    if 2**bits < x.size / 10:                                   # every level is hit
        np.testing.assert_allclose(np.diff(np.unique(q)), step, rtol=1e-9)
    assert np.max(np.abs(q - x)) <= step / 2 * (1 + 1e-9)
    assert np.any(q == 0.0)                                   # mid-tread: 0 is a level


def test_adc_range_is_the_full_scale_span_and_clipping_is_counted():
    q, clipped = sensor.quantise(np.array([-7.0, -5.2, -4.9, 0.1, 4.3, 5.0, 9.0]), 10 / 16, 4)
    # codes -8 ... 7 of step 0.625: range -5 ... 4.375
    assert q.tolist() == [-5.0, -5.0, -5.0, 0.0, 4.375, 4.375, 4.375]
    assert clipped == 3          # -7, 5.0 and 9 lie beyond half a step past the end codes


def test_chain_counts_the_samples_it_clips():
    cfg = {"accelerometer_noise_density": 0.0, "adc_full_scale_m_s2": 20.0, "adc_bits": 12}
    n = 6000
    forces = tone(SensorConfig.from_config(cfg), 1350.0, n, amplitude=30.0)
    ideal = make().process(forces, still(n))["housing_acceleration_m_s2"]
    chain = SensorChain.from_config(cfg)
    got = chain.process(forces, still(n))["housing_acceleration_m_s2"]
    step, half = 20.0 / 4096, 2048
    codes = np.rint(ideal / step)
    assert chain.clipped == np.count_nonzero((codes < -half) | (codes > half - 1)) > 100
    assert got.max() == (half - 1) * step and got.min() == -half * step


# --- tachometer --------------------------------------------------------------------------------

def expected_pulses(times, crossings, width, fs):
    """The tachometer channel: each pulse 0 at its crossing, rising linearly to 1 over
    sensor.TACHO_EDGE_SAMPLES samples, 1 until the crossing + width, falling as it rose."""
    from gear_vibration_sim.sensor import TACHO_EDGE_SAMPLES as EDGE

    g, c, w = times[:, None] * fs, crossings[None, :] * fs, width * fs
    return np.clip(np.minimum(np.minimum((g - c) / EDGE, 1.0), (c + w + EDGE - g) / EDGE),
                   0.0, 1.0).max(axis=1)


def run_tacho(chain, angle, chunks):
    """Pulses (driving shaft) and crossing times over ``chunks`` (sizes) of ``angle``."""
    pulses, crossings, k = [], [], 0
    for m in chunks:
        a = np.vstack([angle[k:k + m], np.full(m, 0.5)])
        pulses.append(chain.process(np.zeros((2, m * chain.config.internal_steps_per_sample)),
                                    a)["tacho_driving"])
        crossings.append(chain.crossings_s["driving"])
        k += m
    return np.concatenate(pulses), np.concatenate(crossings)


def test_tacho_pulses_at_constant_speed_are_60_over_rpm_apart():
    rpm, phase0, fs, width = 1500.0, 1.0, 25600.0, 2e-4
    chain = make(tacho_pulse_width_s=width)
    n = int(1.0 * fs)
    t = np.arange(n) / fs
    angle = np.mod(2 * np.pi * rpm / 60 * t + phase0, 2 * np.pi)
    pulses, crossings = run_tacho(chain, angle, [3000, 1, 7000, n - 10001])
    want = (np.arange(1, 26) - phase0 / (2 * np.pi)) * 60 / rpm
    np.testing.assert_allclose(crossings, want, rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.diff(crossings), 60 / rpm, rtol=1e-9)
    np.testing.assert_allclose(pulses, expected_pulses(t, want, width, fs), rtol=0, atol=1e-9)
    assert pulses.min() == 0.0 and pulses.max() == 1.0
    # the edges' half-height crossings, interpolated between two samples, are the crossings
    # themselves, one sample interval late (a 0/1 pulse timed them only to a sample)
    from gear_vibration_sim.monitoring.angle import pulse_times

    np.testing.assert_allclose(pulse_times(t, pulses), want + 1 / fs, rtol=0, atol=1e-9)


def test_tacho_on_a_speed_ramp_interpolates_the_crossings():
    f0, rate, fs = 20.0, 300.0, 25600.0                    # Hz, Hz/s: 20 → 320 Hz in 1 s
    chain = make()
    t = np.arange(int(fs)) / fs
    angle = np.mod(2 * np.pi * (f0 * t + rate * t**2 / 2), 2 * np.pi)
    _, crossings = run_tacho(chain, angle, [len(t)])
    revs = np.arange(0, int(f0 + rate / 2) + 1)                # t = 0 at angle 0 counts
    want = (-f0 + np.sqrt(f0**2 + 2 * rate * revs)) / rate      # f0 t + rate t²/2 = rev
    want = want[want < t[-1]]
    assert crossings.size == want.size == 170
    np.testing.assert_allclose(crossings, want, rtol=0, atol=1e-7)


def test_tacho_jitter_has_the_set_standard_deviation_and_is_reproducible():
    f, fs, sigma = 200.0, 25600.0, 5e-5
    cfg = {"tacho_jitter_s": sigma, "noise_seed": 3}
    t = np.arange(int(20 * fs)) / fs
    angle = np.mod(2 * np.pi * f * t + 0.3, 2 * np.pi)
    _, crossings = run_tacho(make(**cfg), angle, [len(t)])
    nominal = (np.arange(1, crossings.size + 1) - 0.3 / (2 * np.pi)) / f
    errors = crossings - nominal
    assert crossings.size == 4000
    assert abs(np.mean(errors)) < 4 * sigma / math.sqrt(errors.size)
    assert np.std(errors) == pytest.approx(sigma, rel=0.05)
    _, again = run_tacho(make(**cfg), angle, [1000, 250000, len(t) - 251000])
    np.testing.assert_array_equal(crossings, again)
    _, other = run_tacho(make(**{**cfg, "noise_seed": 4}), angle, [len(t)])
    assert not np.allclose(crossings, other)


def test_a_jitter_larger_than_the_pulse_loses_no_pulse():
    """Every crossing gives a pulse on the channel, however early its jitter puts it: a pulse
    that would start more than a sample before its detection is drawn from the sample before
    (its half-height crossing at the detection sample), else at its jittered instant. Before,
    such pulses were cut at the detection sample and lost when they ended before it: at a
    jitter of 5 pulse widths, 1 ms, 41 of these 75 were drawn; at 0.2 ms, 63."""
    from gear_vibration_sim.monitoring.angle import pulse_times

    fs, width, sigma = 25600.0, 2e-4, 1e-3
    t = np.arange(int(3 * fs)) / fs
    angle = np.mod(2 * np.pi * 25.0 * t + 0.3, 2 * np.pi)
    pulses, crossings = run_tacho(make(tacho_pulse_width_s=width, tacho_jitter_s=sigma,
                                       noise_seed=5), angle, [len(t)])
    detected = np.ceil((np.arange(1, 76) - 0.3 / (2 * np.pi)) / 25.0 * fs)   # first sample past
    drawn = np.maximum(crossings * fs, detected - 1)
    assert crossings.size == 75 and np.count_nonzero(crossings * fs < detected - 1) > 20
    np.testing.assert_allclose(pulse_times(t, pulses) * fs, drawn + 1, rtol=0, atol=1e-6)
    # a crossing at the first sample (angle 0 there) jittered early: drawn from that sample
    at_zero = np.mod(2 * np.pi * 25.0 * t, 2 * np.pi)
    early = 0
    for seed in range(6):
        pulses, crossings = run_tacho(make(tacho_pulse_width_s=width, tacho_jitter_s=sigma,
                                           noise_seed=seed), at_zero, [len(t)])
        found = pulse_times(t, pulses)
        assert found.size == crossings.size == 75
        assert found[0] * fs == pytest.approx(max(crossings[0] * fs, 0.0) + 1, abs=1e-6)
        early += crossings[0] < -1 / fs
    assert early >= 2


# --- streaming ---------------------------------------------------------------------------------

def test_every_channel_is_the_same_whatever_the_chunking():
    cfg = {"accelerometer_noise_density": 1e-3, "adc_bits": 16, "adc_full_scale_m_s2": 5.0,
           "tacho_jitter_s": 3e-5, "noise_seed": 11}
    c = SensorConfig.from_config(cfg)
    n, steps = 20000, c.internal_steps_per_sample
    rng = np.random.default_rng(5)
    forces = signal.lfilter([1.0], [1.0, -0.99], rng.normal(0.0, 10.0, (2, n * steps)))
    t = np.arange(n) / c.sample_rate_hz
    angles = np.mod(np.vstack([2 * np.pi * 37.0 * t, 2 * np.pi * 23.0 * t + 2.0]), 2 * np.pi)
    whole = SensorChain(c)
    ref = whole.process(forces, angles)
    assert 0 < whole.clipped < n and ref["tacho_driving"].sum() > 0
    chunked = SensorChain(c)
    parts: dict[str, list] = {name: [] for name in sensor.SENSOR_CHANNELS}
    sizes = rng.integers(0, 700, 100)
    edges = np.concatenate(([0], np.cumsum(sizes)[np.cumsum(sizes) < n], [n]))
    for a, b in itertools.pairwise(edges):
        out = chunked.process(forces[:, a * steps:b * steps], angles[:, a:b])
        for name in sensor.SENSOR_CHANNELS:
            parts[name].append(out[name])
    for name in sensor.SENSOR_CHANNELS:
        np.testing.assert_allclose(np.concatenate(parts[name]), ref[name], rtol=0,
                                   atol=1e-12 * np.max(np.abs(ref[name])))
    assert chunked.clipped == whole.clipped and chunked.sample == whole.sample == n


def test_wrong_shapes_are_refused():
    chain = make()
    with pytest.raises(ValueError, match="expected forces"):
        chain.process(np.zeros((2, 10)), np.zeros((2, 3)))


# --- parameters --------------------------------------------------------------------------------

@pytest.mark.parametrize("name, value", [
    ("housing_mode_damping_ratios", [0.02, 0.02]),                 # 2 entries for 3 modes
    ("housing_mode_frequencies_hz", [1000.0, 2000.0, 60000.0]),     # above fs_int / 2
    ("housing_mode_frequencies_hz", []),
    ("housing_mode_damping_ratios", [0.02, 1.5, 0.02]),
    ("housing_mode_gains", ["a", 1.0, 2.0]),
    ("housing_mode_gains", 0.5),
    ("adc_bits", 1), ("adc_full_scale_m_s2", 0.0), ("tacho_pulse_width_s", 0.0),
    ("accelerometer_noise_density", -1.0), ("sample_rate_hz", 10.0),
])
def test_bad_sensor_parameters_name_field_value_and_range(name, value):
    with pytest.raises(ParameterError) as err:
        SensorConfig.from_config({name: value})
    assert err.value.name == name and repr(value) in str(err.value)


def test_sensor_fields_defaults_are_valid_and_typed():
    for p in sensor.SENSOR_FIELDS:
        assert p.validate(p.default) == p.default
    c = SensorConfig.from_config({"housing_mode_gains": (1, 2, 3)})
    assert c.housing_mode_gains == (1.0, 2.0, 3.0)


def test_sensor_fields_are_in_the_schema_and_take_ros_double_arrays():
    assert all(params.SCHEMA[p.name] is p for p in sensor.SENSOR_FIELDS)   # one definition
    c = SensorConfig.from_config({**params.defaults(),
                                  "housing_mode_gains": array("d", [0.1, 0.2, 0.3])})
    assert c.housing_mode_gains == (0.1, 0.2, 0.3) and c.sample_rate_hz == 25600.0
