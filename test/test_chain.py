"""The stepper with the sensor chain and the operating profiles (docs/sensor.md, profiles.md)."""

import json
import math

import numpy as np
import pytest

from gear_vibration_sim import geometry, integrate, params, profiles
from gear_vibration_sim.analysis.signals import spectrogram
from gear_vibration_sim.errors import ParameterError
from gear_vibration_sim.integrate import CHANNELS, Stepper, run_steps
from gear_vibration_sim.model import build_system
from gear_vibration_sim.monitoring import NAMES
from gear_vibration_sim.rk4 import system_breaks
from gear_vibration_sim.sensor import SensorChain

CFG = params.defaults()
FS = CFG["sample_rate_hz"]
STEPS = CFG["internal_steps_per_sample"]


def _column(rows, name):
    return rows[:, CHANNELS.index(name)]


def test_constant_profiles_step_as_the_nominal_parameter_vector():
    """With constant profiles the per-sample Ω and F̄_m are the nominal ones: the state after
    n samples is the one of ``run_steps`` (the batch kernel, which reads Ω and F̄_m from the
    parameter vector alone) with the same step, to round-off."""
    stepper = Stepper(CFG)
    system = stepper.system
    x = system.initial_state()
    stepper.advance(2000)
    h = system.scales.omega_n_rad_s / (FS * STEPS)
    assert run_steps(x, system.params, system.tables, system_breaks(system), h, 2000 * STEPS,
                     None) == integrate.OK
    np.testing.assert_allclose(stepper.state, x, rtol=1e-12, atol=1e-12 * np.max(np.abs(x)))


def test_housing_channel_is_the_chain_fed_by_forces_from_the_y_channels():
    """Second method: a stepper at the internal rate (one step per sample, the same RK4 step)
    gives y_i and ẏ_i at every step's ends; the mean of F = k_b f_b(y) + c_b ẏ over each step
    (c_b = 2 ζ_b √(k_b m_i) from the SI parameters), by the trapezoid with its end correction
    (Euler–Maclaurin: exact for a cubic) for k_b y and exactly, c_b Δy / Δt, for the damping,
    through a fresh SensorChain gives the housing channel (the stepper's quadrature: RK4's own
    stages, docs/sensor.md)."""
    n = 3000
    rows = Stepper(CFG).advance(n)
    fine_cfg = params.updated(CFG, {"sample_rate_hz": FS * STEPS,
                                    "internal_steps_per_sample": 1})
    fine = Stepper(fine_cfg).advance(n * STEPS + 1)
    pair = geometry.GearPair.from_config(CFG)
    kb, zb = CFG["bearing_stiffness_n_per_m"], CFG["bearing_damping_ratio"]
    dt = 1.0 / (FS * STEPS)
    forces = np.empty((2, n * STEPS))
    for row, (y, v, m) in enumerate((("y1_m", "y1_velocity_m_s", pair.mass_1_kg),
                                     ("y2_m", "y2_velocity_m_s", pair.mass_2_kg))):
        y, v = _column(fine, y), _column(fine, v)
        mean_y = 0.5 * (y[:-1] + y[1:]) + dt / 12.0 * (v[:-1] - v[1:])
        forces[row] = kb * mean_y + 2 * zb * math.sqrt(kb * m) * np.diff(y) / dt
    assert np.max(np.abs(forces)) > 100.0                          # a real load, kN scale
    chain = SensorChain.from_config(CFG)
    angles = np.stack([_column(rows, "driving_angle_rad"), _column(rows, "driven_angle_rad")])
    expected = chain.process(forces, angles)
    got = _column(rows, "housing_acceleration_m_s2")
    scale = np.max(np.abs(expected["housing_acceleration_m_s2"]))
    assert scale > 1.0                                             # m/s², the housing moves
    # the two quadratures agree to 2.5e-4 of the scale (they part where a stiffness jump lies
    # within a step, which the stepper's sub-steps integrate exactly); the forces at each
    # step's start miss by 0.11, the plain trapezoid (2nd order) by 0.005
    np.testing.assert_allclose(got, expected["housing_acceleration_m_s2"], rtol=0,
                               atol=1e-3 * scale)
    for name in ("tacho_driving", "tacho_driven"):
        np.testing.assert_array_equal(_column(rows, name), expected[name])
    assert np.sum(np.diff(_column(rows, "tacho_driving")) > 0) >= 1   # pulses present


def test_a_perfect_pairs_housing_difference_signal_holds_no_folded_force():
    """The forces' step means keep the stiffness steps' content near the multiples of fs_int
    out of the band (docs/sensor.md, "Forces"). At 1500 rpm and the defaults a revolution is
    4096 steps, so what the chain's rate folds is synchronous with the shaft, at orders
    kZ ± (4096 mod Z): the TSA keeps it and it is all that the difference signal of perfect
    teeth without noise holds. Sampled at each step's start the 23/37 pair's energy ratio was
    1.9e-4, with the means 1.7e-5 (16 steps per sample: 1.7e-6)."""
    from gear_vibration_sim.monitoring import monitor_signal

    cfg = params.updated(CFG, {"teeth_sun": 23, "teeth_planet": 37, "adc_bits": 0,
                               "accelerometer_noise_density": 0.0})
    rows = Stepper(cfg).advance(round(2.4 * FS))
    blocks = monitor_signal(rows[:, 0], _column(rows, "housing_acceleration_m_s2"),
                            np.unwrap(_column(rows, "driving_angle_rad")), 23, 10,
                            settle_s=integrate.settling_time_s(cfg))
    assert len(blocks) >= 3
    for block in blocks:
        assert block.indicators.energy_ratio < 5e-5, block.indicators


def test_the_forces_step_means_converge_at_4th_order_where_the_teeth_part(monkeypatch):
    """Each accepted sub-step enters a step's mean once: without friction the stepper splits a
    step where the teeth part or meet and redoes the sub-step it cut (``rk4.step``), which
    must not count. At 5 N·m and 10 750 rpm the teeth part in a tenth of the samples; the
    means of 8 and 16 steps per sample, over the 8-step grid, against those of 64: the error
    falls 10× per halving (4th order: 16×; a mean that also counted the redone sub-step fell
    2.2×, an outside review)."""
    cfg = params.updated(CFG, {"friction_model": "constant", "friction_coefficient": 0.0,
                               "load_torque_nm": 5.0, "speed_rpm": 10750.0})
    captured: list[np.ndarray] = []
    process_rows = SensorChain.process_rows

    def spy(chain, forces, rows, angle_column, column):
        captured.append(forces.copy())
        process_rows(chain, forces, rows, angle_column, column)

    monkeypatch.setattr(SensorChain, "process_rows", spy)
    n, means = 1500, {}
    for steps in (8, 16, 64):
        captured.clear()
        stepper = Stepper(params.updated(cfg, {"internal_steps_per_sample": steps}))
        stepper.advance(n)
        if steps == 8:
            assert stepper.contact_loss_share > 0.05     # the crossings are there
        means[steps] = np.concatenate(captured, axis=1).reshape(2, 8 * n, steps // 8).mean(axis=2)
    errors = [np.max(np.abs(means[steps] - means[64])) for steps in (8, 16)]
    assert errors[0] / errors[1] > 6.0, errors


def test_torsional_model_has_no_housing_signal_but_tachometers():
    rows = Stepper(params.updated(CFG, {"model": "torsional"})).advance(4000)
    acc = _column(rows, "housing_acceleration_m_s2")
    sigma = CFG["accelerometer_noise_density"] * math.sqrt(FS / 2)
    assert abs(np.std(acc) / sigma - 1.0) < 0.1                   # the sensor noise alone
    assert np.any(_column(rows, "tacho_driving") == 1.0)


def test_sensor_channels_reproducible_across_chunkings_and_runs():
    whole = Stepper(CFG).advance(3000)
    b = Stepper(CFG)
    parts = np.vstack([b.advance(k) for k in (1, 511, 0, 1200, 1288)])
    assert np.array_equal(whole, parts)
    assert np.array_equal(whole, Stepper(CFG).advance(3000))
    other = Stepper(params.updated(CFG, {"noise_seed": 7})).advance(3000)
    acc = CHANNELS.index("housing_acceleration_m_s2")
    assert not np.array_equal(whole[:, acc], other[:, acc])
    np.testing.assert_array_equal(whole[:, :acc], other[:, :acc])   # the model is untouched


def test_live_sensor_change_continues_the_noise():
    """A live change of a sensor parameter rebuilds the chain at the current sample: with the
    housing silenced (zero gains), the noise after the change is the same sequence as a run
    that had the new setting from the start."""
    quiet = params.updated(CFG, {"housing_mode_gains": (0.0, 0.0, 0.0),
                                 "housing_mode_gains_driven": (0.0, 0.0, 0.0), "adc_bits": 0})
    reference = Stepper(params.updated(quiet, {"accelerometer_noise_density": 1e-3}))
    expected = reference.advance(2000)
    stepper = Stepper(quiet)
    stepper.advance(700)
    stepper.update(params.updated(quiet, {"accelerometer_noise_density": 1e-3}))
    got = stepper.advance(1300)
    acc = CHANNELS.index("housing_acceleration_m_s2")
    np.testing.assert_allclose(got[:, acc], expected[700:, acc], rtol=1e-12, atol=0)


def test_adc_clipping_is_counted():
    """The stepper's clipped count = the samples of the ideal-ADC run (same noise) whose code
    round(x / step) falls outside −2^(bits−1) ... 2^(bits−1) − 1."""
    cfg = params.updated(CFG, {"adc_full_scale_m_s2": 10.0, "adc_bits": 12})
    stepper = Stepper(cfg)
    np.vstack([stepper.advance(2000), stepper.advance(2000)])
    ideal = _column(Stepper(params.updated(cfg, {"adc_bits": 0})).advance(4000),
                    "housing_acceleration_m_s2")
    code = np.rint(ideal / (10.0 / 2**12))
    beyond = int(np.sum((code < -2**11) | (code > 2**11 - 1)))
    assert stepper.adc_clipped_samples == beyond > 100
    stepper.update(params.updated(cfg, {"adc_full_scale_m_s2": 20.0}))  # rebuilt: counts on
    stepper.advance(100)
    assert stepper.adc_clipped_samples >= beyond


def test_run_up_mesh_frequency_follows_the_ramp():
    """The issue's run-up, 300 → 3000 rpm over 20 s: the mesh-frequency peak of the housing
    acceleration's spectrogram (0.32 s segments, parabolic interpolation) follows
    z1 · n(t) / 60 within 1 %; mesh phase and shaft angles stay continuous."""
    cfg = params.updated(CFG, {"speed_rpm": 300.0, "speed_profile": "ramp",
                               "speed_profile_end_rpm": 3000.0,
                               "speed_profile_duration_s": 20.0})
    stepper = Stepper(cfg)
    rows = np.vstack([stepper.advance(int(FS)) for _ in range(20)])
    t = rows[:, 0]
    spec = spectrogram(_column(rows, "housing_acceleration_m_s2"), FS, segment=8192,
                       overlap=0.5)
    profile = profiles.speed_profile(cfg)
    predicted = CFG["teeth_sun"] * profile.value(spec.time) / 60.0
    df = spec.frequency[1] - spec.frequency[0]
    errors = []
    for j, f0 in enumerate(predicted):
        band = np.flatnonzero(np.abs(spec.frequency - f0) < 0.08 * f0)
        i = band[np.argmax(spec.amplitude[band, j])]
        a, b, c = np.log(spec.amplitude[i - 1:i + 2, j])
        peak = spec.frequency[i] + 0.5 * df * (a - c) / (a - 2 * b + c)
        errors.append(peak / f0 - 1.0)
    assert np.max(np.abs(errors)) < 0.01, np.max(np.abs(errors))
    # the phase is the exact integral of the speed: revolutions from the driving angle
    turns = np.unwrap(_column(rows, "driving_angle_rad")) / (2 * np.pi)
    np.testing.assert_allclose(turns - turns[0], profile.cycles(0.0, t), atol=1e-6)
    assert stepper.mesh_frequency_hz == pytest.approx(
        build_system(cfg).mesh_frequency_hz * 3000.0 / 300.0, rel=1e-12)


def test_load_profile_changes_the_mean_mesh_force():
    """A load step doubles the mean mesh force (F_m = T/r_b1) without touching the phase."""
    cfg = params.updated(CFG, {"load_profile": "steps", "load_profile_steps": "0.05:200"})
    rows = Stepper(cfg).advance(int(0.1 * FS))
    base = Stepper(CFG).advance(int(0.1 * FS))
    w = _column(rows, "mesh_force_n")
    rb1 = geometry.GearPair.from_config(CFG).base_radius_1_m
    late = slice(int(0.08 * FS), None)
    assert np.mean(w[late]) == pytest.approx(200.0 / rb1, rel=0.02)
    assert np.mean(_column(base, "mesh_force_n")[late]) == pytest.approx(100.0 / rb1, rel=0.02)
    np.testing.assert_array_equal(_column(rows, "mesh_phase"), _column(base, "mesh_phase"))


def test_live_profile_change_restarts_at_the_current_time():
    stepper = Stepper(CFG)
    stepper.advance(1000)
    stepper.update(params.updated(CFG, {"speed_profile": "ramp",
                                        "speed_profile_end_rpm": 3000.0,
                                        "speed_profile_duration_s": 1.0}))
    t0 = 1000 / FS
    assert stepper.speed_profile.start_s == pytest.approx(t0)
    assert stepper.speed_profile.position(t0 + 0.5) == "ramp 50 % (2250 rpm)"
    assert stepper.load_profile.kind == "constant"


def test_bad_profile_refused_before_apply():
    stepper = Stepper(CFG)
    with pytest.raises(ParameterError) as err:
        stepper.prepare(params.updated(CFG, {"speed_profile": "steps"}))
    assert err.value.name == "speed_profile_steps"


def _live_blocks(cfg, seconds):
    """The node's condition-indicator blocks of a run of ``cfg`` from rest: the stepper's rows
    fed tick by tick (512 samples) to ``live_views.driving_gear_monitor``, as the stream does.
    (monitor, blocks, the run's rows)."""
    from gear_vibration_sim.ros import live_views

    stepper = Stepper(cfg)
    monitor = live_views.driving_gear_monitor(cfg, CHANNELS, stepper.system)
    channel = CHANNELS.index(integrate.vibration_channel(CHANNELS))
    blocks, run = [], []
    for _ in range(math.ceil(seconds * FS / 512)):
        rows = stepper.advance(512)
        blocks += monitor.feed(rows[:, 0], rows[:, channel],
                               _column(rows, live_views.MONITOR_ANGLE))
        run.append(rows)
    return monitor, blocks, np.concatenate(run)


def test_na4_of_a_healthy_run_from_rest_stays_gaussian_after_the_start_up():
    """The start-up transient (the model at its static equilibrium, the housing at rest; NA4 was
    ~3e-5 after the first block): the node's monitor starts after integrate.settling_time_s, so
    NA4 of a healthy, stationary run stays at its value for a Gaussian residual, 3 (the sensor
    noise raised to dominate the healthy residual), block after block, and at the block's own
    residual kurtosis (NA4 of one block; the running variance of a stationary run is that
    block's). Without the skip the first block is revolution 1, the first with the
    interpolation's margin before it: inside the settling time, but past the impact of the
    start, which a block from the first sample held (its transient held NA4's denominator up:
    NA4 collapsed below 0.1)."""
    from gear_vibration_sim.integrate import settling_time_s
    from gear_vibration_sim.monitoring.indicators import central_moment

    cfg = params.updated(CFG, {"accelerometer_noise_density": 2e-3})
    monitor, blocks, _ = _live_blocks(cfg, 2.4)
    settle_s = settling_time_s(cfg)
    assert monitor.settle_s == settle_s > 0
    assert blocks[0].start_s >= settle_s and len(blocks) >= 5
    for block in blocks:
        r = block.components.residual
        kurtosis = central_moment(r, 4) / central_moment(r, 2) ** 2
        assert abs(block.indicators.na4 - 3.0) < 0.5, block.indicators
        assert block.indicators.na4 == pytest.approx(kurtosis, rel=0.2)
    _, unsettled, _ = _live_blocks(params.updated(cfg, {"monitor_settle_time_constants": 0.0}),
                                2.4)
    assert unsettled[0].start_s == pytest.approx(60 / CFG["speed_rpm"])
    assert unsettled[0].start_s < settle_s
    assert all(abs(b.indicators.na4 - 3.0) < 0.5 for b in unsettled), unsettled


def test_monitor_of_the_nodes_run_gives_the_nodes_blocks(tmp_path):
    """The node's monitor and ``gear-vibration-sim monitor`` (true angle) pick their angle grid
    by one rule, tsa.points_per_revolution, the node from its configuration (1500 rpm at
    25.6 kHz: 1024 samples per revolution exactly), monitor from the recorded angle (1024 plus
    round-off, which once doubled its grid to 2048 points and raised NA4 of the healthy residual
    from ~2.9 to 3.4-3.6). So the same run gives the same blocks and indicators."""
    from gear_vibration_sim.cli import main

    cfg = params.updated(CFG, {"accelerometer_noise_density": 2e-3})
    assert FS * 60 / cfg["speed_rpm"] == 1024
    monitor, blocks, rows = _live_blocks(cfg, 1.3)
    assert monitor.points == 1024 and len(blocks) >= 2
    run, out = tmp_path / "run.npz", tmp_path / "blocks.csv"
    np.savez(run, data=rows, channels=np.array(CHANNELS), config=np.array(json.dumps(cfg)))
    assert main(["monitor", str(run), "--gear", "driving", "--true-angle",
                 "--out", str(out)]) == 0
    table = np.loadtxt(out, delimiter=",", skiprows=1, ndmin=2)
    header = out.read_text().splitlines()[0].split(",")
    assert len(table) >= len(blocks)
    for row, block in zip(table, blocks, strict=False):
        assert row[header.index("start_s")] == pytest.approx(block.start_s, abs=1e-12)
        for name in NAMES:
            assert row[header.index(name)] == pytest.approx(getattr(block.indicators, name),
                                                            rel=1e-6), name
