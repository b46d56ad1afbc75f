"""The equations of motion: Jacobian, static equilibrium, and the linear limit against theory."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gear_vibration_sim import faults as F
from gear_vibration_sim import friction, geometry, model, params, stiffness, unread
from gear_vibration_sim.errors import ParameterError
from gear_vibration_sim.integrate import CHANNELS, Stepper
from gear_vibration_sim.model import PHASE, P, parameter_vector, unit_system

BEARING = dict(mass_ratio=(0.25, 0.4), bearing_stiffness=(0.5, 0.8),
               bearing_damping=(0.02, 0.03))


def _rhs(system, x):
    out = np.empty(model.STATE_SIZE)
    model.rhs(x, system.params, system.tables, out)
    return out


def _systems():
    n = 64
    phase = np.arange(n) / n
    k = 1.0 + 0.3 * np.cos(2 * np.pi * phase) + 0.05 * np.sin(6 * np.pi * phase)
    g = 0.03 * np.sign(phase - 0.4) + 0.01 * phase
    common = dict(damping_ratio=0.05, mean_force=0.3, error_amplitude=0.2, backlash=0.5,
                  excitation_frequency=1.3)
    yield unit_system(parameter_vector("gear-bearing", **common, **BEARING,
                                       bearing_clearance=0.1, bearing_load=(0.1, -0.2),
                                       drive_stiffness=0.15), k, g)
    yield unit_system(parameter_vector("gear-bearing", **common, **BEARING, sinusoidal=True,
                                       stiffness_variation=0.2), k, g)
    yield unit_system(parameter_vector("torsional", **common, drive_stiffness=0.4), k, g)
    # two tooth pairs with deviations (excess material on pair 0, less on pair 1): at p = 0.2
    # (p - b = -0.3) pair 0 is compressed and pair 1 apart, the per-pair path of elastic_force
    pairs = np.vstack([0.6 + 0.1 * np.cos(2 * np.pi * phase),
                       0.5 + 0.05 * np.sin(4 * np.pi * phase)])
    deviation = np.vstack([0.3 + 0.1 * np.sin(2 * np.pi * phase), np.full(n, -0.4)])
    base = unit_system(parameter_vector("gear-bearing", **common, **BEARING), pairs.sum(0), g)
    yield dataclasses.replace(base, tables=model.kernel_tables(pairs.sum(0), g, pairs, deviation))


def test_per_pair_force_is_the_sum_over_the_pairs():
    """W_e = sum_j k_j max(p - b + delta_j, 0) + k min(p + b, 0) at a table node, against the
    pair-by-pair sum written out here, on each side of every pair's contact."""
    system = list(_systems())[-1]
    tables, p = system.tables, system.params
    i = 20
    k = tables[i, model.SLOT_ROWS::2]
    delta = tables[i, model.SLOT_ROWS + 1::2] / k
    b = p[model.I_BACKLASH]
    x = np.array([0.1, 0.1, 0.1, 0.1, 0.0, 0.0, i / tables.shape[0]])
    for dte in (1.7, 0.2, -0.05, -0.3, -1.9):
        x[P] = dte
        terms = model.phase_terms(x[PHASE], p, tables)
        want = np.sum(k * np.maximum(dte - b + delta, 0.0)) + k.sum() * min(dte + b, 0.0)
        got = model.accelerations_at(*x[:PHASE], terms, p, tables)[3]
        assert got == pytest.approx(want, rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("system", list(_systems()),
                         ids=["table-drive-train", "sinusoid", "torsional-drive-train",
                              "deviations"])
@pytest.mark.parametrize("p_value", [1.7, 0.2, -1.9])  # in contact, in the gap, back flank
def test_jacobian_matches_central_differences(system, p_value):
    # phase in the middle of a table cell, y away from the clearance edges (±0.1)
    x = np.array([0.4, -0.3, -0.6, 0.2, p_value, 0.7, 20.5 / 64])
    jac = np.empty((7, 7))
    model.jacobian(x, system.params, system.tables, jac)
    fd = np.empty((7, 7))
    h = 1e-6
    for j in range(7):
        dx = np.zeros(7)
        dx[j] = h
        fd[:, j] = (_rhs(system, x + dx) - _rhs(system, x - dx)) / (2 * h)
    np.testing.assert_allclose(jac, fd, rtol=1e-6, atol=1e-7)
    assert np.all(jac[PHASE] == 0.0)


@pytest.mark.parametrize("drive", [0.0, 0.3])    # free gears; a drive train's couplings
def test_initial_state_is_static_equilibrium_and_mesh_force_balances_load(drive):
    # with a drive train the couplings carry the mean force at rest (model docstring)
    vector = parameter_vector("gear-bearing", damping_ratio=0.05, mean_force=0.4,
                              error_amplitude=0.0, backlash=1.0, excitation_frequency=0.7,
                              **BEARING, bearing_clearance=0.2, bearing_load=(0.1, 0.3),
                              drive_stiffness=drive)
    system = unit_system(vector)
    x = system.initial_state()
    np.testing.assert_allclose(_rhs(system, x)[:6], 0.0, atol=1e-14)
    # the teeth carry the load: W = F_m pushes gear 1 to -y and gear 2 to +y
    terms = model.phase_terms(x[PHASE], system.params, system.tables)
    w = model.accelerations_at(*x[:PHASE], terms, system.params, system.tables)[3]
    assert w == pytest.approx(0.4)
    assert x[P] == pytest.approx(1.4)
    assert x[model.Y1] < 0 < x[model.Y2]


@pytest.mark.parametrize("force", [0.4, -0.4])   # working flanks, back flanks
@pytest.mark.parametrize("drive", [0.0, 0.3])
def test_initial_state_balances_friction_on_either_flank(force, drive):
    # constant k̄ = 1 and friction gain g: W = F_m + g W_c on the working flanks, F_m − g W on the
    # back ones (friction opposes the sliding whichever flanks touch)
    g = 0.06
    system = unit_system(parameter_vector("torsional", damping_ratio=0.05, mean_force=force,
                                          error_amplitude=0.0, backlash=1.0,
                                          excitation_frequency=0.7, drive_stiffness=drive),
                         gain_table=np.full(8, g))
    x = system.initial_state()
    assert abs(_rhs(system, x)[model.P_VELOCITY]) < 1e-14
    assert x[P] == pytest.approx(force / (1 - g) + 1 if force > 0 else force / (1 + g) - 1)


def _steady_amplitude(system, samples_per_period=200, periods_transient=150):
    """Run to steady state; return the complex amplitude of each state at the forcing frequency."""
    omega = system.excitation_frequency
    period = 2 * np.pi / omega
    cfg = {"sample_rate_hz": samples_per_period / period, "internal_steps_per_sample": 4}
    stepper = Stepper(cfg, system, sensor=False)
    stepper.advance(periods_transient * samples_per_period)
    data = stepper.advance(samples_per_period * 10)
    tau = data[:, 0]
    cols = {"p": 3, "y1": 1, "y2": 2}
    basis = np.exp(1j * omega * tau)
    return {name: 2 * np.mean(data[:, c] * np.conj(basis)) for name, c in cols.items()}, \
        {name: np.mean(data[:, c]) for name, c in cols.items()}


@pytest.mark.parametrize("omega", [0.6, 1.0, 1.6])
def test_torsional_linear_limit_matches_forced_oscillator(omega):
    # x'' + 2ζx' + x = F + e Ω² cos Ωτ  ->  x = F + A cos(Ωτ - θ)
    zeta, force, err = 0.07, 0.3, 0.1
    system = unit_system(parameter_vector("torsional", damping_ratio=zeta, mean_force=force,
                                          error_amplitude=err, backlash=0.0,
                                          excitation_frequency=omega))
    amp, mean = _steady_amplitude(system)
    expected = err * omega ** 2 / (1 - omega ** 2 + 2j * zeta * omega)
    assert abs(amp["p"]) == pytest.approx(abs(expected), rel=1e-4)
    assert np.angle(amp["p"]) == pytest.approx(np.angle(expected), abs=1e-4)
    assert mean["p"] == pytest.approx(force, rel=1e-4)


def test_gear_bearing_linear_limit_matches_harmonic_balance():
    """Constant stiffness, no backlash: the 3-DOF system is linear; solve its frequency response.

    Independent of the code's structure: assembled here from the second-order equations
    M q'' + C q' + K q = f in q = [y1, y2, x] with x = p + e (x the torsional coordinate).
    """
    omega, zeta, err, force = 0.9, 0.05, 0.1, 0.2
    (mr1, mr2), (k11, k22), (xi1, xi2) = (0.25, 0.4), (0.5, 0.8), (0.02, 0.03)
    system = unit_system(parameter_vector("gear-bearing", damping_ratio=zeta, mean_force=force,
                                          error_amplitude=err, backlash=0.0,
                                          excitation_frequency=omega, **BEARING))
    amp, mean = _steady_amplitude(system)
    # W = (x + y1 - y2 - e) + 2ζ (x' + y1' - y2' - e'), e = err cos Ωτ;
    # y1'' + 2ξ1 y1' + k11 y1 = -mr1 W;  y2'' + 2ξ2 y2' + k22 y2 = mr2 W;  x'' = F - W
    s = 1j * omega
    mesh = 1 + 2 * zeta * s
    a = np.array([[s ** 2 + 2 * xi1 * s + k11 + mr1 * mesh, -mr1 * mesh, mr1 * mesh],
                  [-mr2 * mesh, s ** 2 + 2 * xi2 * s + k22 + mr2 * mesh, -mr2 * mesh],
                  [mesh, -mesh, s ** 2 + mesh]])
    rhs_e = np.array([mr1, -mr2, 1.0]) * mesh * err   # the error enters through W
    y1, y2, x = np.linalg.solve(a, rhs_e)
    assert amp["y1"] == pytest.approx(y1, rel=1e-4)
    assert amp["y2"] == pytest.approx(y2, rel=1e-4)
    assert amp["p"] == pytest.approx(x + y1 - y2 - err, rel=1e-4)
    # static part: W = F, y1 = -mr1 F/k11, y2 = mr2 F/k22
    assert mean["y1"] == pytest.approx(-mr1 * force / k11, rel=1e-5)
    assert mean["y2"] == pytest.approx(mr2 * force / k22, rel=1e-5)
    assert mean["p"] == pytest.approx(force, rel=1e-5)


def test_parameter_index_names_the_vector():
    assert model.param_index("excitation_frequency") == model.I_OMEGA
    assert len(model.PARAMETERS) == model.N_PARAMETERS
    with pytest.raises(model.ParameterError):
        model.param_index("omega")
    assert math.isclose(unit_system(parameter_vector(
        "torsional", damping_ratio=0.1, mean_force=0.1, error_amplitude=0.1, backlash=1.0,
        excitation_frequency=1.5)).excitation_frequency, 1.5)


# --- the physical entry against Newton's laws in SI ------------------------------------------

def _si_reference(cfg, first_row, times):
    """Integrate the SI equations of docs/model.md §5 with gear rotations θ1, θ2 (scipy DOP853).

    Built from the geometry, stiffness and friction tables, not from ``model``'s scaling; starts
    at the stepper's first sample (x = dte + e − y1 + y2, θ2 = 0). Friction needs a normal
    force: none with the teeth apart, max(W, 0) on the working flanks (p > b), max(−W, 0) on the
    back flanks (p < −b), whose pairs sit at the working positions of phase 2φ_P + 1/2 − φ
    (φ_P: pitch point; mirror image of the pair, teeth p/2 thick). A drive train (friction off)
    is its two couplings to ends turning at constant speed, k_t1/I1 = k_t2/I2 with the series
    stiffness k_d referred to the driving shaft, twisted to carry the torques about the mean
    quasi-static deflection under them (W = F_m/(1 − ḡ) with the friction torques' mean gain,
    x_s = b + W ⟨1/k⟩ − y1 + y2, each bearing at rest).
    """
    pair = geometry.GearPair.from_config(cfg)
    mesh = stiffness.mesh_stiffness(pair, cfg)
    table = friction.friction_table(pair, mesh, cfg)
    rb1, rb2 = pair.base_radius_1_m, pair.base_radius_2_m
    m1, m2, i1, i2 = pair.mass_1_kg, pair.mass_2_kg, pair.inertia_1_kg_m2, pair.inertia_2_kg_m2
    m_c = 1 / (rb1 ** 2 / i1 + rb2 ** 2 / i2)
    c_h = 2 * cfg["mesh_damping_ratio"] * np.sqrt(mesh.mean_n_per_m * m_c)
    kb, fb, gap = (cfg["bearing_stiffness_n_per_m"], cfg["bearing_static_load_n"],
                   cfg["bearing_clearance_m"])
    cb1, cb2 = (2 * cfg["bearing_damping_ratio"] * np.sqrt(kb * m) for m in (m1, m2))
    t1 = cfg["load_torque_nm"]
    f_mesh = pair.teeth_1 * cfg["speed_rpm"] / 60
    e_a, b = cfg["transmission_error_m"], cfg["half_backlash_m"]
    n = mesh.phase.size
    ext = np.append(mesh.phase, 1.0)
    k_d = cfg["drive_stiffness_nm_per_rad"]
    kt1 = k_d / rb1 ** 2 * (rb1 ** 2 + i1 * rb2 ** 2 / i2)
    kt2 = kt1 * i2 / i1
    # at rest the relative rotation's equation reads F_m − W + ḡ W = 0, ḡ the mean over the
    # mesh cycle of the friction torques' gain m_c (r_b1 a_1/I1 − r_b2 a_2/I2) per newton
    gain = m_c * (rb1 * table.torque_arm_driving_m / i1 - rb2 * table.torque_arm_driven_m / i2)
    w_s = t1 / rb1 / (1 - np.mean(gain))
    y_s = [load / kb + np.copysign(gap, load) for load in (-fb - w_s, fb + w_s)]
    ref1 = (b + w_s * np.mean(1 / mesh.stiffness_n_per_m) - y_s[0] + y_s[1]) / rb1   # θ2 = 0

    def periodic(values):
        return lambda phi: np.interp(phi % 1.0, ext, np.append(values, values[0]))

    arm1, arm2 = periodic(table.torque_arm_driving_m), periodic(table.torque_arm_driven_m)
    assert n == cfg["stiffness_table_points"]
    mirror = 2 * (-pair.s_start_m / pair.base_pitch_m) + 0.5

    def friction_torques(p, w, phi):
        if p > b:
            normal, at = max(w, 0.0), phi
        elif p < -b:
            normal, at = max(-w, 0.0), mirror - phi
        else:
            return 0.0, 0.0
        return arm1(at) * normal, arm2(at) * normal

    def f(t, s):
        y1, v1, y2, v2, th1, w1, th2, w2 = s
        phi = f_mesh * t
        e = e_a * np.cos(2 * np.pi * phi)
        de = -e_a * 2 * np.pi * f_mesh * np.sin(2 * np.pi * phi)
        p = rb1 * th1 - rb2 * th2 + y1 - y2 - e
        dp = rb1 * w1 - rb2 * w2 + v1 - v2 - de
        w = mesh.at(phi % 1.0) * model.dead_zone(p, b) + c_h * dp
        m_1, m_2 = friction_torques(p, w, phi)
        return [v1, (-cb1 * v1 - kb * model.dead_zone(y1, gap) - w - fb) / m1,
                v2, (-cb2 * v2 - kb * model.dead_zone(y2, gap) + w + fb) / m2,
                w1, (t1 - kt1 * (th1 - ref1) - rb1 * w + m_1) / i1,
                w2, (-t1 * rb2 / rb1 - kt2 * th2 + rb2 * w + m_2) / i2]

    col = {c: first_row[i] for i, c in enumerate(CHANNELS)}
    x0 = col["dte_m"] + e_a - col["y1_m"] + col["y2_m"]
    dx0 = col["dte_velocity_m_s"] - col["y1_velocity_m_s"] + col["y2_velocity_m_s"]  # ė(0) = 0
    s0 = [col["y1_m"], col["y1_velocity_m_s"], col["y2_m"], col["y2_velocity_m_s"],
          x0 / rb1, dx0 / rb1, 0.0, 0.0]
    sol = solve_ivp(f, (0, times[-1]), s0, method="DOP853", t_eval=times, rtol=1e-8,
                    atol=1e-12, max_step=1 / (f_mesh * n))
    y1, _, y2, _, th1, _, th2, _ = sol.y
    dte = rb1 * th1 - rb2 * th2 + y1 - y2 - e_a * np.cos(2 * np.pi * f_mesh * times)
    return {"y1_m": y1, "y2_m": y2, "dte_m": dte}


@pytest.mark.parametrize("changes", [
    # in contact, with friction, preloaded bearings with clearance
    {"friction_model": "constant", "friction_coefficient": 0.08, "bearing_clearance_m": 2e-6,
     "bearing_static_load_n": 500.0},
    # light load and a large error: the teeth separate ~10 % of the time, ISO friction
    {"load_torque_nm": 10.0, "transmission_error_m": 1e-5, "speed_rpm": 6000.0,
     "internal_steps_per_sample": 32},
    # small backlash: double-sided impacts, back-flank contact with constant friction; the
    # impacts amplify differences (error x20 per 50 samples from sample 150 on), so a shorter,
    # finer run (RK4 steps over the contact and W = 0 corners: 2nd order there)
    {"load_torque_nm": 5.0, "transmission_error_m": 2e-5, "half_backlash_m": 5e-6,
     "speed_rpm": 6000.0, "friction_model": "constant", "friction_coefficient": 0.08,
     "internal_steps_per_sample": 128},
    # a stiff drive train holding both shafts (preloaded bearings with clearance), with and
    # without friction
    {"drive_stiffness_nm_per_rad": 1e5, "friction_model": "constant",
     "friction_coefficient": 0.0, "bearing_clearance_m": 2e-6, "bearing_static_load_n": 500.0,
     "transmission_error_m": 5e-6},
    {"drive_stiffness_nm_per_rad": 1e5, "friction_model": "constant",
     "friction_coefficient": 0.08, "bearing_clearance_m": 2e-6, "bearing_static_load_n": 500.0,
     "transmission_error_m": 5e-6},
], ids=["contact-friction-clearance", "contact-loss", "back-flank", "drive-train",
        "drive-train-friction"])
def test_physical_entry_follows_newtons_laws_in_si(changes):
    cfg = params.updated(params.defaults(), {"stiffness_table_points": 256,
                                             "internal_steps_per_sample": 16, **changes})
    stepper = Stepper(cfg)
    data = stepper.advance(200 if cfg["half_backlash_m"] == 5e-6 else 400)   # 25.6 kHz
    if cfg["transmission_error_m"] > 5e-6:
        assert stepper.contact_loss_share > 0.05
    if cfg["half_backlash_m"] == 5e-6:
        assert np.mean(data[:, CHANNELS.index("dte_m")] < -5e-6) > 0.05
    ref = _si_reference(cfg, data[0], data[:, 0])
    for c in ("y1_m", "y2_m", "dte_m"):
        got = data[:, CHANNELS.index(c)]
        assert np.max(np.abs(got - ref[c])) < 5e-4 * np.ptp(ref[c]), c


def test_dimensionless_entry_gives_the_physical_response():
    """Equal gears (so one mass ratio fits both): the dimensionless numbers worked out here from
    the SI quantities, given as parameter_set 'dimensionless', reproduce the physical run."""
    phys = params.updated(params.defaults(), {
        "teeth_sun": 25, "teeth_planet": 25, "stiffness_table_points": 256,
        "bearing_static_load_n": 300.0, "bearing_clearance_m": 1e-6, "speed_rpm": 9000.0,
        "transmission_error_m": 8e-6, "load_torque_nm": 20.0})
    pair = geometry.GearPair.from_config(phys)
    k_m = stiffness.mesh_stiffness(pair, phys).mean_n_per_m
    m = pair.mass_1_kg
    rb = pair.base_radius_1_m
    m_c = 1 / (2 * rb ** 2 / pair.inertia_1_kg_m2)
    w_n = np.sqrt(k_m / m_c)
    b_c = phys["half_backlash_m"]
    kb = phys["bearing_stiffness_n_per_m"]
    dimless = params.updated(phys, {
        "parameter_set": "dimensionless",
        "damping_ratio": phys["mesh_damping_ratio"],
        "mean_force": phys["load_torque_nm"] / rb / (k_m * b_c),
        "error_amplitude": phys["transmission_error_m"] / b_c,
        "backlash": 1.0,
        "excitation_frequency": 2 * np.pi * 25 * phys["speed_rpm"] / 60 / w_n,
        "mass_ratio": m_c / m,
        "bearing_stiffness": kb / (m * w_n ** 2),
        "bearing_damping": phys["bearing_damping_ratio"] * np.sqrt(kb / m) / w_n,
        "bearing_clearance": phys["bearing_clearance_m"] / b_c,
        "bearing_load": phys["bearing_static_load_n"] / (m * w_n ** 2 * b_c)})
    a, b = Stepper(phys), Stepper(dimless)
    assert a.system.scales == b.system.scales
    assert a.mesh_frequency_hz == pytest.approx(25 * 9000 / 60, rel=1e-12)
    assert b.mesh_frequency_hz == pytest.approx(a.mesh_frequency_hz, rel=1e-12)
    np.testing.assert_allclose(b.system.params, a.system.params, rtol=1e-12, atol=1e-15)
    ra, rb_ = a.advance(2000), b.advance(2000)
    assert a.contact_loss_share > 0.0     # a nonlinear case
    scale = np.abs(ra).max(axis=0) + 1e-300
    np.testing.assert_allclose(rb_ / scale, ra / scale, rtol=0, atol=1e-9)


def test_ignored_parameters_are_exactly_those_that_leave_the_system_unchanged():
    """Every parameter ignored_parameters names leaves the dimensionless trajectory unchanged,
    and a sample of the others changes it (the guard of sweeps and --set is honest); a tooth
    fault with the sinusoidal stiffness, which would change nothing, is refused instead."""
    from gear_vibration_sim.integrate import run_batch
    from gear_vibration_sim.model import build_system
    from gear_vibration_sim.unread import ignored_parameters

    def numbers(cfg):
        s = build_system(cfg)
        return run_batch(s.initial_state()[None, :], s.params[None, :], s.tables,
                         np.array([0.05]), 0, 40, 10)

    for changes in ({}, {"parameter_set": "dimensionless"}, {"stiffness_model": "sinusoidal"},
                    {"friction_model": "constant"}, {"fractal_dimension": 0},
                    {"model": "torsional"},
                    {"model": "torsional", "parameter_set": "dimensionless"},
                    {"pair": "internal", "fillet_foundation": False}):
        cfg = params.updated(params.defaults(), changes)
        base = numbers(cfg)
        ignored = ignored_parameters(cfg)
        for name in sorted(ignored):
            spec = params.SCHEMA[name]
            if spec.type not in (int, float) or spec.high is None or spec.exclusive:
                continue
            changed = None
            for other in (spec.high, spec.low):     # an end the other parameters allow
                try:
                    changed = params.updated(cfg, {name: other}) if other != spec.default \
                        else None
                except ParameterError:
                    continue
                if changed is not None:
                    break
            assert changed is not None, name
            if spec.group == "faults" and F.labels(F.Faults.from_config(changed)):
                with pytest.raises(ParameterError, match=name):
                    numbers(changed)
                continue
            np.testing.assert_array_equal(numbers(changed), base,
                                          err_msg=f"{name} with {changes}")
    physical = params.defaults()
    assert "excitation_frequency" in ignored_parameters(physical)
    assert "speed_rpm" not in ignored_parameters(physical)
    dimensionless = params.updated(physical, {"parameter_set": "dimensionless"})
    assert "excitation_frequency" not in ignored_parameters(dimensionless)
    for name in ("excitation_frequency", "damping_ratio", "bearing_stiffness", "mass_ratio"):
        changed = params.updated(dimensionless, {name: 0.7})
        assert not np.array_equal(numbers(changed), numbers(dimensionless)), name
    torsional = params.updated(dimensionless, {"model": "torsional"})
    assert {"bearing_stiffness", "mass_ratio", "bearing_stiffness_n_per_m"} <= \
        ignored_parameters(torsional)     # a review swept them: identical diagrams


@pytest.mark.parametrize("profile", ["constant", "ramp", "sine"])
def test_what_a_recorded_run_does_not_read_leaves_its_samples_unchanged(profile):
    """ignored_parameters(sampled=True) beyond the dynamics' own: the stream parameters that
    split or pace the same samples and the profile fields the running kind does not read; the
    samples of a Stepper (the recorded path, sensor chain included) stay bit for bit, while
    a field the kind reads changes them."""
    cfg = params.updated(params.defaults(), {
        "sample_rate_hz": 5000.0, "internal_steps_per_sample": 8, "stiffness_table_points": 256,
        "speed_profile": profile, "speed_profile_end_rpm": 1800.0,
        "speed_profile_amplitude_rpm": 200.0, "speed_profile_period_s": 0.02})
    base = Stepper(cfg).advance(300)
    read = unread.ignored_parameters(cfg) - unread.ignored_parameters(cfg, sampled=True)
    assert read >= {n for n, s in params.SCHEMA.items() if s.group == "sensor"} | {
        "sample_rate_hz", "speed_profile"}     # what a run reads beyond the dynamics
    assert unread.ignored_parameters(cfg, sampled=True) <= unread.ignored_parameters(cfg)
    unread_names = sorted(n for n in unread.ignored_parameters(cfg, sampled=True)
                          if params.SCHEMA[n].group in ("stream", "profile"))
    assert {"publish_rate_hz", "time_scale", "frame_id"} <= set(unread_names)
    other = {"publish_rate_hz": 10.0, "time_scale": 3.0, "frame_id": "x",
             "speed_profile_end_rpm": 900.0, "speed_profile_duration_s": 0.3,
             "speed_profile_amplitude_rpm": 50.0, "speed_profile_period_s": 0.05,
             "speed_profile_steps": "0.01:1600", "load_profile_end_nm": 50.0,
             "load_profile_duration_s": 0.3, "load_profile_amplitude_nm": 5.0,
             "load_profile_period_s": 0.05, "load_profile_steps": "0.01:120"}
    for name in unread_names:
        if name in other:
            changed = Stepper(params.updated(cfg, {name: other[name]})).advance(300)
            np.testing.assert_array_equal(changed, base, err_msg=name)
    read = {"constant": "speed_rpm", "ramp": "speed_profile_end_rpm",
            "sine": "speed_profile_amplitude_rpm"}[profile]
    assert read not in unread_names
    assert not np.array_equal(Stepper(params.updated(cfg, {read: other.get(read, 1400.0)}))
                              .advance(300), base)


@pytest.mark.parametrize("changes", [
    {"accelerometer_noise_density": 0.0, "tacho_jitter_s": 0.0},
    {"adc_bits": 0},
    {"pair": "internal", "fillet_foundation": False},
])
def test_what_the_sensor_chain_or_the_pair_leaves_unread_leaves_the_samples_unchanged(changes):
    """Read by a recorded run only in some settings (a review ran datasets of these with
    bit-identical samples): the noise seed without noise or jitter, the ADC span of an ideal
    ADC, the teeth of the gear the pair does not have, root_bore_ratio without the fillet
    foundation. (The torsional model's housing modes, driven by no bearing force, still set
    the settling time the condition indicators wait for: read, a review found.)"""
    cfg = params.updated(params.defaults(), {
        "sample_rate_hz": 5000.0, "internal_steps_per_sample": 8, "stiffness_table_points": 256,
        **changes})
    base = Stepper(cfg).advance(300)
    other = {"noise_seed": 7, "adc_full_scale_m_s2": 100.0, "teeth_sun": 21,
             "teeth_ring": 79, "root_bore_ratio": 3.0}
    newly = unread.ignored_parameters(cfg, sampled=True) - unread.ignored_parameters(
        params.defaults(), sampled=True)
    tried = sorted(newly & set(other))
    assert tried
    for name in tried:
        changed = Stepper(params.updated(cfg, {name: other[name]})).advance(300)
        np.testing.assert_array_equal(changed, base, err_msg=name)
        assert unread.unread_reason(cfg, name, sampled=True) is not None


def test_what_a_dimensionless_recorded_run_does_not_read_leaves_its_samples_unchanged():
    """The paper presets' parameter_set=dimensionless: every numeric parameter that
    ignored_parameters(sampled=True) names leaves a Stepper's samples bit for bit; the speed
    and load (the profiles' bases) and the half backlash (b_c, the length of every SI channel)
    are read, and change them (an outside review found them refused as unread)."""
    cfg = params.updated(params.defaults(), {
        "parameter_set": "dimensionless", "friction_model": "constant",
        "sample_rate_hz": 5000.0, "internal_steps_per_sample": 8,
        "stiffness_table_points": 256})
    base = Stepper(cfg).advance(200)
    ignored = unread.ignored_parameters(cfg, sampled=True)
    assert {"speed_rpm", "load_torque_nm", "half_backlash_m"}.isdisjoint(ignored)
    tried = []
    for name in sorted(ignored):
        spec = params.SCHEMA[name]
        if spec.type not in (int, float) or spec.high is None or spec.exclusive:
            continue
        for other in (spec.high, spec.low):
            try:
                changed = params.updated(cfg, {name: other}) if other != spec.default else None
            except ParameterError:
                continue
            if changed is not None:
                break
        else:
            continue
        if spec.group == "faults" and F.labels(F.Faults.from_config(changed)):
            continue                    # a fault acts: not an ignored one's doing
        np.testing.assert_array_equal(Stepper(changed).advance(200), base, err_msg=name)
        tried.append(name)
    assert len(tried) > 10
    for name, value in (("speed_rpm", 1200.0), ("half_backlash_m", 2e-5)):
        assert not np.array_equal(Stepper(params.updated(cfg, {name: value})).advance(200),
                                  base), name


@pytest.mark.parametrize("drive_nm_per_rad", [0.0, 2e5])
def test_decay_rates_are_those_of_the_linear_equations_in_si(drive_nm_per_rad):
    """System.decay_rates_per_s (the Jacobian at the start, averaged over a mesh cycle) against
    the eigenvalues of the SI equations assembled here from the gears and bearings, friction
    off, at the mean mesh stiffness k_m: q = (y1, y2, x), p = x + y1 − y2 = d·q,
    M q̈ + C q̇ + K q = 0 with M = diag(m1, m2, m_c), K = diag(k_b, k_b, κ) + k_m d dᵀ,
    C = diag(c_b1, c_b2, 0) + c_h d dᵀ, c_h = 2ζ m_c ω_n, c_bi = 2ζ_b √(k_b m_i), κ = k_d/r_b1²
    the drive train's spring on the relative rotation x (module docstring); and the torsional
    pair's p″ + 2ζp′ + (k̄ + κ̄) p = 0: σ = ζ ω_n whatever k̄ and κ̄."""
    cfg = params.updated(params.defaults(), {"friction_model": "constant",
                                             "friction_coefficient": 0.0,
                                             "drive_stiffness_nm_per_rad": drive_nm_per_rad})
    system = model.build_system(cfg)
    pair = geometry.GearPair.from_config(cfg)
    m1, m2 = pair.mass_1_kg, pair.mass_2_kg
    m_c = 1.0 / (pair.base_radius_1_m ** 2 / pair.inertia_1_kg_m2
                 + pair.base_radius_2_m ** 2 / pair.inertia_2_kg_m2)
    k_m = system.scales.stiffness_n_per_m
    w_n = math.sqrt(k_m / m_c)
    kb, zb = cfg["bearing_stiffness_n_per_m"], cfg["bearing_damping_ratio"]
    d = np.array([1.0, -1.0, 1.0])
    mass = np.diag([m1, m2, m_c])
    k = np.diag([kb, kb, drive_nm_per_rad / pair.base_radius_1_m ** 2]) + k_m * np.outer(d, d)
    c = (np.diag([2 * zb * math.sqrt(kb * m1), 2 * zb * math.sqrt(kb * m2), 0.0])
         + 2 * cfg["mesh_damping_ratio"] * m_c * w_n * np.outer(d, d))
    a = np.block([[np.zeros((3, 3)), np.eye(3)],
                  [-np.linalg.solve(mass, k), -np.linalg.solve(mass, c)]])
    expected = np.sort(-np.linalg.eigvals(a).real)
    rates = system.decay_rates_per_s()
    assert rates.shape == (6,) and rates[0] < rates[-1] / 5          # bearing modes slowest
    np.testing.assert_allclose(rates, expected, rtol=5e-3)
    torsional = model.build_system(params.updated(cfg, {"model": "torsional"}))
    np.testing.assert_allclose(torsional.decay_rates_per_s(),
                               cfg["mesh_damping_ratio"] * torsional.scales.omega_n_rad_s,
                               rtol=1e-12)


# --- the drive train -------------------------------------------------------------------------

def _first_order_n(cfg, revolutions=10):
    """Amplitude (N) of the mesh force's first driving-shaft order over ``revolutions`` after
    5 revolutions of start-up."""
    stepper = Stepper(cfg, sensor=False)
    per_rev = round(cfg["sample_rate_hz"] * 60 / cfg["speed_rpm"])
    stepper.advance(5 * per_rev)
    w = stepper.advance(revolutions * per_rev)[:, CHANNELS.index("mesh_force_n")]
    return 2 * abs(np.mean(w * np.exp(-2j * np.pi * np.arange(w.size) / per_rev))), w.mean()


def test_a_drive_train_turns_an_eccentricity_into_load_modulation():
    """The driving gear's eccentricity e = 20 µm approaches the flanks once per revolution
    (25 Hz). Against a drive train of κ = k_d/r_b1² on the relative rotation, far below every
    mode (the slowest, the bearings', near 3 kHz) the mesh force's first shaft order is the
    quasi-static e / (1/κ + 1/k_m + 2/k_b): the couplings, the mesh at its mean stiffness and
    both bearings along the line of action in series (docs/faults.md, Eccentricity). Free
    gears take the approach up by their relative rotation: a few newtons. The couplings carry
    the mean torque (the mean mesh force within 0.2 % of the free gears')."""
    cfg = params.updated(params.defaults(), {"friction_model": "constant",
                                             "friction_coefficient": 0.0,
                                             "eccentricity_driving_m": 20e-6})
    pair = geometry.GearPair.from_config(cfg)
    k_m = stiffness.mesh_stiffness(pair, cfg).mean_n_per_m
    free, free_mean = _first_order_n(cfg)
    for k_d in (5e3, 6.7e4):    # a soft coupling; one 40 mm steel shaft of 0.3 m (driven rigid)
        got, mean = _first_order_n(params.updated(cfg, {"drive_stiffness_nm_per_rad": k_d}))
        kappa = k_d / pair.base_radius_1_m ** 2
        want = 20e-6 / (1 / kappa + 1 / k_m + 2 / cfg["bearing_stiffness_n_per_m"])
        assert got == pytest.approx(want, rel=0.02), k_d
        assert mean == pytest.approx(free_mean, rel=2e-3)
        assert free < 0.05 * got


@pytest.mark.parametrize("drive_nm_per_rad", [0.0, 6.7e4, 1e6])
def test_the_step_bound_holds_the_stiffest_mode(drive_nm_per_rad):
    """System.highest_frequency (the RK4 step rule's bound) at or above the highest undamped
    frequency of the linear equations at the largest mesh stiffness, drive train included:
    q = (y1, y2, p), q'' = -A q, the square root of A's largest eigenvalue (at 1 MN*m/rad
    the bound without the drive train's terms was 1.47 against 1.83, an outside review)."""
    system = model.build_system(params.updated(
        params.defaults(), {"drive_stiffness_nm_per_rad": drive_nm_per_rad}))
    p = system.params
    k, kappa = float(np.max(system.k_table)), p[model.I_DRIVE]
    mr1, mr2, k11, k22 = (p[i] for i in (model.I_MR1, model.I_MR2, model.I_K11, model.I_K22))
    a = np.array([[k11 + mr1 * k, 0.0, mr1 * k],
                  [0.0, k22 + mr2 * k, -mr2 * k],
                  [k11 - kappa, kappa - k22, k * (1 + mr1 + mr2) + kappa]])
    assert system.highest_frequency >= math.sqrt(np.max(np.linalg.eigvals(a).real))


def test_the_quasi_static_approach_is_the_root_of_the_pairs_force():
    """model.quasi_static_approach against a root finder on the pairs' force
    sum_j max(k_j u + s_j, 0) = w sample by sample (scipy brentq), with pairs set back so far
    that some stay apart, and its slope c = du/dw against a difference quotient."""
    from scipy.optimize import brentq
    rng = np.random.default_rng(3)
    n = 200
    pairs = rng.uniform(0.2, 0.8, (3, n)) * (rng.uniform(size=(3, n)) > 0.2)
    pairs[0] = np.maximum(pairs[0], 0.1)                      # some pair touches everywhere
    deviation = rng.uniform(-2.0, 1.0, (3, n))
    tables = model.kernel_tables(pairs.sum(0), np.zeros(n), pairs, deviation)
    w = 0.7
    u, c = model.quasi_static_approach(tables, w)

    def force(x, i):
        return np.sum(np.maximum(pairs[:, i] * (x + deviation[:, i]), 0.0)) - w
    want = np.array([brentq(force, -10.0, 10.0, args=(i,), xtol=1e-14) for i in range(n)])
    np.testing.assert_allclose(u, want, rtol=0, atol=1e-12)
    apart = (pairs > 0) & (want[None, :] + deviation < 0)
    assert apart.any()                                         # the case the mean missed
    up, _ = model.quasi_static_approach(tables, w + 1e-7)
    np.testing.assert_allclose(c, (up - u) / 1e-7, rtol=1e-6)


@pytest.mark.parametrize("teeth", [{}, {"wear_depth_driven_m": 40e-6}, {"accuracy_grade": 6}])
def test_the_couplings_carry_the_set_torque_whatever_the_teeth(teeth):
    """The mean mesh force with a stiff drive train (1 MN*m/rad) equals the free gears' within
    0.5 %: the couplings' reference follows the quasi-static approach, also where worn pairs
    stay apart (40 um of wear, deeper than the 5 um static deflection: a mean of the
    compliance over every pair made it 4 % high, an outside review)."""
    cfg = params.updated(params.defaults(), {"friction_model": "constant",
                                             "friction_coefficient": 0.0, **teeth})
    _, free = _first_order_n(cfg, revolutions=5)
    _, held = _first_order_n(params.updated(cfg, {"drive_stiffness_nm_per_rad": 1e6}),
                             revolutions=5)
    assert held == pytest.approx(free, rel=5e-3)


def test_the_couplings_follow_a_load_profile():
    """A load step 100 -> 200 N*m (load_profile steps) with a stiff drive train: each step's
    mean mesh force equals the free gears' within 0.5 % (the couplings' twist follows F_m per
    sample, model.refresh_drive_reference in the stepper; held at the 100 N*m twist, the
    step's mean mesh force was 3.8 kN instead of 7.0)."""
    cfg = params.updated(params.defaults(), {"friction_model": "constant",
                                             "friction_coefficient": 0.0,
                                             "load_profile": "steps",
                                             "load_profile_steps": "0.4:200"})
    per_rev = round(cfg["sample_rate_hz"] * 60 / cfg["speed_rpm"])
    means = []
    for k_d in (0.0, 1e6):
        w = Stepper(params.updated(cfg, {"drive_stiffness_nm_per_rad": k_d}),
                    sensor=False).advance(20 * per_rev)[:, CHANNELS.index("mesh_force_n")]
        means.append([w[3 * per_rev:10 * per_rev].mean(), w[13 * per_rev:].mean()])
    free, held = np.array(means)
    assert free[1] == pytest.approx(2 * free[0], rel=0.01)
    np.testing.assert_allclose(held, free, rtol=5e-3)
