"""mesh.RevolutionMesh: the tables over the hunting period against per-pair references."""

import dataclasses
import math

import numpy as np
import pytest

from gear_vibration_sim import faults as F
from gear_vibration_sim import model, params
from gear_vibration_sim.accuracy import FlankTolerances, draw_deviations
from gear_vibration_sim.errors import ParameterError
from gear_vibration_sim.friction import friction_gain, friction_table
from gear_vibration_sim.geometry import GearPair
from gear_vibration_sim.mesh import (
    MEMORY_TARGET_MB,
    RevolutionMesh,
    hunting_cycles,
    shaft_angles,
    slot_teeth,
    table_cycles,
)
from gear_vibration_sim.stiffness import MeshStiffness, mesh_stiffness

POINTS = 256


def config(kind="external", **changes):
    base = {"pair": kind, "stiffness_table_points": POINTS, "fractal_dimension": 0}
    return params.updated(params.defaults(), {**base, **changes})


def build(cfg, cycles=None):
    pair = GearPair.from_config(cfg)
    return pair, RevolutionMesh.build(pair, cfg, cycles)


def cycle_of(table, name, c):
    """Samples of cycle c of a (J, N) or (N,) table."""
    a = getattr(table, name)
    n = table.points_per_cycle
    return a[..., c * n:(c + 1) * n]


def reference_pair_stiffness(pair, cfg, faults, c):
    """(J, n) each slot's stiffness in cycle c by faults.pair_stiffness_n_per_m, tooth by tooth."""
    s = pair.contact_positions(np.arange(POINTS) / POINTS).T
    out = np.zeros(s.shape)
    for j, row in enumerate(s):
        t1, t2 = (c - j) % pair.teeth_1, (c - j) % pair.teeth_2
        touch = np.isfinite(row)
        out[j, touch] = F.pair_stiffness_n_per_m(pair, faults, t1, t2, row[touch],
                                                 cfg["fillet_foundation"],
                                                 cfg["root_bore_ratio"])
    return out


def test_shaft_angles_and_slot_teeth_follow_the_convention():
    pair = GearPair.from_config(params.defaults())
    z1, z2 = pair.teeth_1, pair.teeth_2
    a1, a2 = shaft_angles(np.array([0.0, z1 / 2, z1, z2, -1e-18, 1.0]), pair)
    np.testing.assert_allclose(a1, [0, math.pi, 0, 2 * math.pi * (z2 % z1) / z1, 0,
                                    2 * math.pi / z1], atol=1e-12)
    np.testing.assert_allclose(a2, [0, math.pi * z1 / z2, 2 * math.pi * z1 / z2, 0, 0,
                                    2 * math.pi / z2], atol=1e-12)
    assert np.all((a1 >= 0) & (a1 < 2 * math.pi)) and np.all((a2 >= 0) & (a2 < 2 * math.pi))
    m = hunting_cycles(pair)
    assert m == 589
    t1, t2 = slot_teeth(pair, np.arange(m), 2)
    assert (t1[0, 0], t2[0, 0]) == (0, 0) and (t1[1, 1], t2[1, 1]) == (0, 0)
    # every driving tooth meets every driven tooth exactly once per hunting period
    assert len(set(zip(t1[0], t2[0], strict=True))) == z1 * z2
    np.testing.assert_array_equal(slot_teeth(pair, np.arange(m) + m, 2)[0], t1)


@pytest.mark.parametrize("kind, fractal", [("external", 1.4), ("internal", 1.5)])
def test_identical_teeth_over_many_cycles_equal_the_tiled_mesh_period(kind, fractal):
    cfg = config(kind, fractal_dimension=fractal)
    pair = GearPair.from_config(cfg)
    healthy = RevolutionMesh.build(pair, cfg)
    assert healthy.cycles == 1
    cycles = hunting_cycles(pair) if kind == "external" else pair.teeth_1
    table = RevolutionMesh.build(pair, cfg, cycles)
    base = mesh_stiffness(pair, cfg)
    period = friction_table(pair, base, cfg)
    assert table.cycles == cycles and table.samples == cycles * POINTS
    for t in (healthy, table):
        reps = t.cycles
        np.testing.assert_allclose(t.pair_stiffness_n_per_m,
                                   np.tile(base.pair_stiffness_n_per_m.T, reps), rtol=1e-12)
        np.testing.assert_allclose(t.stiffness_n_per_m, np.tile(base.stiffness_n_per_m, reps),
                                   rtol=1e-12)
        for name, ref in (("friction_force_ratio", period.force_ratio),
                          ("friction_torque_arm_driving_m", period.torque_arm_driving_m),
                          ("friction_gain", friction_gain(period, pair))):
            np.testing.assert_allclose(getattr(t, name), np.tile(ref, reps), rtol=1e-12,
                                       atol=1e-15, err_msg=name)
        np.testing.assert_array_equal(t.pair_deviation_m, 0.0)


def test_a_cracked_driving_tooth_acts_only_while_it_is_in_contact():
    tooth = 4
    cfg = config(crack_depth_m=2e-3, crack_tooth=tooth)
    pair, table = build(cfg)
    faults = F.Faults.from_config(cfg)
    assert table.cycles == pair.teeth_1 == table_cycles(pair, faults)
    healthy = mesh_stiffness(pair, cfg).pair_stiffness_n_per_m.T
    slots = healthy.shape[0]
    for c in range(table.cycles):
        k = cycle_of(table, "pair_stiffness_n_per_m", c)
        np.testing.assert_allclose(k, reference_pair_stiffness(pair, cfg, faults, c),
                                   rtol=1e-12, atol=0)
        for j in range(slots):
            changed = not np.array_equal(k[j], healthy[j])
            # slot 0 in cycles tooth, tooth + z1, ...; slot j, j cycles later
            assert changed == ((c - j) % pair.teeth_1 == tooth), (c, j)
            if changed:
                touch = healthy[j] > 0
                assert np.all(k[j][touch] < healthy[j][touch])


def test_the_friction_follows_the_load_shares_of_the_faulty_cycle():
    cfg = config(crack_depth_m=3e-3, crack_tooth=2, friction_model="iso")
    pair, table = build(cfg)
    faults = F.Faults.from_config(cfg)
    c = 3   # tooth 2 in slot 1
    k = reference_pair_stiffness(pair, cfg, faults, c).T
    base = mesh_stiffness(pair, cfg)
    ref = friction_table(pair, MeshStiffness(base.phase, k.sum(axis=1), k,
                                             base.pair_position_m), cfg)
    np.testing.assert_allclose(cycle_of(table, "friction_force_ratio", c), ref.force_ratio,
                               rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(cycle_of(table, "friction_gain", c), friction_gain(ref, pair),
                               rtol=1e-12, atol=1e-15)
    healthy = friction_table(pair, base, cfg).force_ratio
    assert not np.allclose(cycle_of(table, "friction_force_ratio", c), healthy)
    np.testing.assert_array_equal(cycle_of(table, "friction_force_ratio", 0), healthy)


def test_a_spalled_driven_tooth_changes_the_stiffness_on_its_spall_only():
    tooth = 7
    cfg = config(spall_gear="driven", spall_tooth=tooth, spall_length_m=1.5e-3,
                 spall_width_ratio=0.4, spall_center_m=1e-3)
    pair, table = build(cfg)
    faults = F.Faults.from_config(cfg)
    assert table.cycles == pair.teeth_2
    lo, hi = F.spall_interval(pair, faults)
    s = table.pair_position_m
    for c in (tooth, tooth + 1):
        j = c - tooth
        k = cycle_of(table, "pair_stiffness_n_per_m", c)
        np.testing.assert_allclose(k, reference_pair_stiffness(pair, cfg, faults, c),
                                   rtol=1e-12)
        healthy = mesh_stiffness(pair, cfg).pair_stiffness_n_per_m.T[j]
        on = (s[j] >= lo) & (s[j] <= hi)
        assert on.any() and np.all(k[j][on] < healthy[on])
        np.testing.assert_allclose(k[j][~on], healthy[~on], rtol=1e-14)


def test_a_broken_tooth_leaves_single_contact_where_there_was_double():
    tooth, ratio = 5, 0.6
    cfg = config(breakage_tooth=tooth, breakage_ratio=ratio, friction_model="constant",
                 friction_coefficient=0.05)
    pair, table = build(cfg)
    # the broken driving tooth leads (slot 1) in the cycle after it entered; its tip circle
    # r_a1 - ratio h_a meets the line of action at s_end'
    tip = pair.addendum_radius_1_m - ratio * pair.addendum_coefficient * pair.module_m
    s_end = math.sqrt(tip ** 2 - pair.base_radius_1_m ** 2) - pair.pitch_roll_1_m
    s = table.pair_position_m
    k = cycle_of(table, "pair_stiffness_n_per_m", tooth + 1)
    healthy = mesh_stiffness(pair, cfg).pair_stiffness_n_per_m.T
    lost = np.isfinite(s[1]) & (s[1] > s_end + 1e-12)
    assert lost.any() and np.all(healthy[1][lost] > 0)
    np.testing.assert_array_equal(k[1][lost], 0.0)
    np.testing.assert_allclose(k[1][~lost], healthy[1][~lost], rtol=1e-14)
    np.testing.assert_allclose(k[0], healthy[0], rtol=1e-14)
    # single contact: slot 0 carries all the load, the friction force is eta mu
    force = cycle_of(table, "friction_force_ratio", tooth + 1)
    eta = np.sign(pair.sliding_velocity(s[0][lost], 1.0))
    np.testing.assert_allclose(force[lost], 0.05 * eta, rtol=1e-12)


def test_accuracy_grade_zero_gives_no_deviation_and_grade_six_stays_within_iso():
    """A tooth's flank sits within the cumulative pitch tolerance F_pT of its place (the running
    sum of the single pitch deviations) plus half its profile slope tolerance."""
    pair, perfect = build(config(accuracy_grade=0, accuracy_seed=5))
    assert perfect.cycles == 1
    np.testing.assert_array_equal(perfect.pair_deviation_m, 0.0)
    cfg = config(accuracy_grade=6, accuracy_seed=5)
    pair, table = build(cfg)
    assert table.cycles == hunting_cycles(pair)
    bound = 0.0
    for z in (pair.teeth_1, pair.teeth_2):
        tol = FlankTolerances.of(6, z * pair.module_m, pair.module_m)
        bound += tol.cumulative_pitch_m + tol.profile_slope_m / 2
    delta = table.pair_deviation_m
    assert 0 < np.abs(delta).max() <= bound
    # the pair's deviation is the sum of its two teeth's, at the slot's contact positions
    d1, d2 = draw_deviations(pair, 6, 5)
    s = table.pair_position_m
    for c in (0, 40, 588):
        got = cycle_of(table, "pair_deviation_m", c)
        for j in range(s.shape[0]):
            touch = np.isfinite(s[j])
            t1, t2 = (c - j) % pair.teeth_1, (c - j) % pair.teeth_2
            ref = (d1.profile_deviation_m(t1, s[j][touch], pair.s_start_m, pair.s_end_m)
                   + d2.profile_deviation_m(t2, s[j][touch], pair.s_start_m, pair.s_end_m))
            np.testing.assert_allclose(got[j][touch], ref, rtol=1e-12, atol=1e-20)
            np.testing.assert_array_equal(got[j][~touch], 0.0)
    np.testing.assert_array_equal(table.pair_stiffness_n_per_m,
                                  np.tile(mesh_stiffness(pair, cfg).pair_stiffness_n_per_m.T,
                                          table.cycles))


def test_an_accuracy_grade_on_one_gear_is_that_gears_share_of_both():
    """accuracy_gear: the driving or driven gear alone keeps the teeth the seed draws for it
    with both (the other gear perfect), so the tables repeat after its own teeth, and the two
    one-gear tables add up to the both-gear one (a pair's deviation is its two teeth's sum)."""
    pair, both = build(config(accuracy_grade=6, accuracy_seed=5))
    d1, d2 = draw_deviations(pair, 6, 5)
    alone = {}
    for gear, z, kept, perfect in (("driving", pair.teeth_1, d1, 1), ("driven", pair.teeth_2,
                                                                     d2, 0)):
        drawn = draw_deviations(pair, 6, 5, gear)
        np.testing.assert_array_equal(drawn[1 - perfect].pitch_m, kept.pitch_m)
        np.testing.assert_array_equal(drawn[1 - perfect].profile_slope_m, kept.profile_slope_m)
        assert not np.any(drawn[perfect].pitch_m) and not np.any(drawn[perfect].profile_slope_m)
        _, alone[gear] = build(config(accuracy_grade=6, accuracy_seed=5, accuracy_gear=gear))
        assert alone[gear].cycles == z
    for c in (0, 40, 588):
        np.testing.assert_allclose(
            cycle_of(both, "pair_deviation_m", c),
            cycle_of(alone["driving"], "pair_deviation_m", c % pair.teeth_1)
            + cycle_of(alone["driven"], "pair_deviation_m", c % pair.teeth_2),
            rtol=1e-12, atol=1e-20)


def test_eccentricity_is_a_once_per_revolution_deviation_of_amplitude_e():
    e, phase = 2e-5, 30.0
    pair, table = build(config(eccentricity_driven_m=e, eccentricity_phase_driven_deg=phase))
    assert table.cycles == pair.teeth_2
    delta = table.pair_deviation_m[0]
    touch = table.pair_stiffness_n_per_m[0] > 0   # slot 0: all but the late entries
    assert touch.mean() > 0.99
    theta = 2 * math.pi * np.arange(table.samples) / (POINTS * pair.teeth_2)
    alpha = pair.operating_pressure_angle_rad
    np.testing.assert_allclose(delta[touch],
                               -e * np.sin(theta + math.radians(phase) - alpha)[touch],
                               rtol=0, atol=1e-18)


def _pair_fourier(pair, h, shift_1, shift_2):
    """Second method: the h-th Fourier coefficient (complex, N/m) over a mesh period of the
    healthy mesh stiffness with the contact moved by constant shifts on each flank (gear g
    meets its mate at s + shift_g): each pair contributes its stiffness over its whole contact,
    from gear 2's tip (s = s_start - shift_2) to gear 1's (s_end - shift_1), integrated by
    Gauss-Legendre on the exact interval, 1/k = 1/k_h + C_1(s + shift_1) + C_2(s + shift_2)."""
    from gear_vibration_sim.stiffness import hertz_stiffness

    x, w = np.polynomial.legendre.leggauss(400)
    a, b = pair.s_start_m - shift_2, pair.s_end_m - shift_1
    s = 0.5 * (b - a) * x + 0.5 * (a + b)
    compliance = (1 / hertz_stiffness(pair.youngs_modulus_pa, pair.poisson_ratio,
                                      pair.face_width_m)
                  + F.tooth_integrals(pair, F.Faults(), 1, 0, s + shift_1).total()
                  + F.tooth_integrals(pair, F.Faults(), 2, 0, s + shift_2).total())
    wave = np.exp(-2j * math.pi * h * (s - pair.s_start_m) / pair.base_pitch_m)
    return 0.5 * (b - a) * np.sum(w * wave / compliance) / pair.base_pitch_m


@pytest.mark.parametrize("kind, e, points", [("external", 1e-4, 1024), ("internal", 3e-5, 4096)])
def test_eccentricity_modulates_the_contact_with_the_sidebands_of_perturbation_theory(kind, e,
                                                                                    points):
    """An eccentric driving gear (0.1 mm on the sun, 30 um on the planet): the mesh stiffness
    over its revolution has sidebands at GMF +- f_driving and 2 GMF +- f_driving as
    first-order perturbation theory predicts from the healthy pair, within 2 %: with the
    contact shifts u_g(theta) = Re(U_g e^(i theta)) of eccentric_contact_shift_m and
    D_g,h = dK_h/du_g (K_h the h-th Fourier coefficient of the healthy mesh stiffness with
    constant shifts, _pair_fourier, by central differences), the sideband at order z h +- 1 is
    |sum_g U_g D_g,h| (conj(U_g) for -). The table samples the pair entries on its grid
    (1024 points: 9 um; the planet's smaller shifts need 4096 points, 1024 give 2.4 %). The
    internal pair's contact ratio of 1.94 leaves its mesh harmonics small against the entry
    steps that the shift moves: its modulation is strong (sidebands ~10 % of the harmonic at
    30 um) and at 0.1 mm the second-order terms reach 5 %."""
    phase = math.radians(30.0)
    cfg = config(kind, eccentricity_driving_m=e, eccentricity_phase_driving_deg=30.0,
                 stiffness_table_points=points)
    tolerance = 0.02
    pair, table = build(cfg)
    z = pair.teeth_1
    assert table.cycles == z               # one revolution of the driving gear
    k = table.stiffness_n_per_m
    amplitude = 2 * np.abs(np.fft.rfft(k)) / k.size
    theta = 2 * math.pi * np.arange(4096) / 4096
    d = F.eccentric_offset_m(pair, 1, e, phase, theta)
    shift = [2 * np.mean(u * np.exp(-1j * theta))
             for u in F.eccentric_contact_shift_m(pair, -d[0], -d[1])]
    eps = 1e-7
    for h in (1, 2):
        slope = [(_pair_fourier(pair, h, eps, 0) - _pair_fourier(pair, h, -eps, 0)) / (2 * eps),
                 (_pair_fourier(pair, h, 0, eps) - _pair_fourier(pair, h, 0, -eps)) / (2 * eps)]
        upper = abs(shift[0] * slope[0] + shift[1] * slope[1])
        lower = abs(np.conj(shift[0]) * slope[0] + np.conj(shift[1]) * slope[1])
        assert amplitude[z * h + 1] == pytest.approx(upper, rel=tolerance)
        assert amplitude[z * h - 1] == pytest.approx(lower, rel=tolerance)
        assert min(upper, lower) > 0.01 * amplitude[z * h]   # percent of the mesh harmonic


def test_wear_is_the_same_on_every_tooth_at_each_pairs_load_share():
    """The table's wear is faults.wear_depth_m at each slot's position with the pair's share of
    the load computed here from the potential-energy pair stiffness at s and a base pitch
    either side (smooth teeth), its largest the depth given."""
    pair, table = build(config(wear_depth_driving_m=2e-5))
    assert table.cycles == 1
    s = table.pair_position_m
    touch = np.isfinite(s)

    def k(x):
        return F.pair_stiffness_n_per_m(pair, F.Faults(), 0, 0, x)
    share = k(s[touch]) / sum(k(s[touch] + m * pair.base_pitch_m) for m in (-1, 0, 1))
    np.testing.assert_allclose(table.pair_deviation_m[touch],
                               -F.wear_depth_m(pair, 1, s[touch], share, 2e-5), rtol=1e-9)
    assert math.isclose(table.pair_deviation_m.min(), -2e-5, rel_tol=1e-9)


def test_faults_on_both_gears_repeat_after_exactly_the_hunting_period():
    cfg = config(crack_depth_m=2e-3, crack_tooth=1, breakage_gear="driven", breakage_tooth=3,
                 breakage_ratio=0.5)
    pair, table = build(cfg)
    m = hunting_cycles(pair)
    assert table.cycles == m
    k = table.stiffness_n_per_m
    for shift in (pair.teeth_1, pair.teeth_2):   # the proper divisors of 589 = 19 x 31
        assert not np.array_equal(np.roll(k, shift * POINTS), k)
    # cycle c holds the pair (c mod z1, c mod z2) in slot 0: tooth 1 meets the broken tooth
    # 3 once per hunting period
    both = [c for c in range(m) if c % pair.teeth_1 == 1 and c % pair.teeth_2 == 3]
    assert len(both) == 1


@pytest.mark.parametrize("kind, cycles", [("external", 589), ("internal", 2511)])
def test_all_faults_at_once_fit_the_memory_bound_at_the_default_points(kind, cycles):
    """Every fault at once on both gears: the tables span the hunting period (2511 cycles for
    the planet-ring pair, 165 MB as N samples of every row) and hold <= 50 MB; on the default
    pair, so do the kernel and output tables a stepper holds (48.25 MB)."""
    cfg = params.updated(params.defaults(), {
        "pair": kind, "crack_depth_m": 2e-3, "crack_tooth": 3, "spall_gear": "driven",
        "spall_tooth": 5, "spall_length_m": 2e-3, "spall_width_ratio": 0.5,
        "breakage_tooth": 7, "breakage_ratio": 0.5, "wear_depth_driving_m": 1e-5,
        "wear_depth_driven_m": 1e-5, "eccentricity_driving_m": 2e-5,
        "eccentricity_driven_m": 3e-5, "accuracy_grade": 6})
    pair = GearPair.from_config(cfg)
    table = RevolutionMesh.build(pair, cfg)
    assert table.cycles == cycles and table.points_per_cycle == 1024
    assert table.nbytes <= MEMORY_TARGET_MB * 1e6
    for name in ("pair_stiffness_n_per_m", "pair_deviation_m", "friction_gain"):
        assert np.all(np.isfinite(getattr(table, name))), name
        assert getattr(table, name).flags.c_contiguous
    # the kernels' rows, assembled together, are the properties assembled one by one
    rows = table.kernel_rows()
    for field in dataclasses.fields(rows):
        np.testing.assert_array_equal(getattr(rows, field.name), getattr(table, field.name))
    if kind == "external":   # what a stepper of the default pair holds for its kernels too
        system = model.build_system(cfg)
        assert system.tables.nbytes + system.output_tables.nbytes <= MEMORY_TARGET_MB * 1e6


@pytest.mark.parametrize("changes, name", [({"crack_tooth": 19}, "crack_tooth"),
                                           ({"breakage_gear": "driven", "breakage_tooth": 31},
                                            "breakage_tooth"),
                                           ({"eccentricity_driving_m": 1e-3},
                                            "eccentricity_driving_m")])
def test_faults_that_do_not_fit_the_pair_are_refused(changes, name):
    cfg = config(**changes)
    with pytest.raises(ParameterError, match=name):
        RevolutionMesh.build(GearPair.from_config(cfg), cfg)


def test_a_forced_period_must_fit_the_faults():
    cfg = config(crack_depth_m=1e-3)
    pair = GearPair.from_config(cfg)
    with pytest.raises(ValueError, match="multiple of 19"):
        RevolutionMesh.build(pair, cfg, cycles=31)


def test_a_breakage_that_would_part_the_mesh_is_refused_at_the_next_pairs_entry():
    """A broken driving tooth may leave no earlier than the next pair enters, s_end' = s_start
    + p_b, and a broken driven one enter no later than the pair ahead leaves, s_start' = s_end
    - p_b: in Cartesian coordinates, its reduced tip circle then passes through that point of
    the line of action (the limit's ratio from the tip radius, not from
    faults.contact_interval). Just below, the pair's contact and the next one's meet; just
    above, the change is refused naming breakage_ratio and the limit, and the tables are not
    built (the gap the model ran through before: a ratio of 1 let the gears part)."""
    from gear_vibration_sim.errors import inside

    pair = GearPair.from_config(config())
    alpha = pair.operating_pressure_angle_rad
    u = np.array([math.sin(alpha), math.cos(alpha)])      # the line of action through P
    pitch = np.array([pair.pitch_radius_1_m, 0.0])
    h_a = pair.addendum_coefficient * pair.module_m
    cases = (("driving", np.zeros(2), pair.s_start_m + pair.base_pitch_m,
              pair.addendum_radius_1_m),
             ("driven", np.array([pair.centre_distance_m, 0.0]),
              pair.s_end_m - pair.base_pitch_m, pair.addendum_radius_2_m))
    for gear, centre, s_limit, tip in cases:
        expected = (tip - np.linalg.norm(pitch + s_limit * u - centre)) / h_a
        limit = F.max_breakage_ratio(pair, gear)
        assert limit == pytest.approx(expected, rel=1e-9) and 0.7 < limit < 0.85
        near = F.Faults(breakage_gear=gear, breakage_tooth=2, breakage_ratio=limit * 0.999)
        start, end = F.contact_interval(pair, near.checked(pair), 2, 2)
        if gear == "driving":
            assert 0 < end - (pair.s_start_m + pair.base_pitch_m) < 1e-5
        else:
            assert 0 < (pair.s_end_m - pair.base_pitch_m) - start < 1e-5
        with pytest.raises(ParameterError,
                           match=f"'breakage_ratio'.*breakage_ratio ≤ {inside(limit, 'high')} "):
            build(config(breakage_gear=gear, breakage_tooth=2, breakage_ratio=limit * 1.001))


@pytest.mark.parametrize("kind, gear, eccentricity_m", [
    ("external", "driving", 3.2e-4), ("external", "driven", 3.2e-4),
    ("internal", "driven", 1.9e-4)])
def test_with_eccentricity_the_breakage_limit_keeps_every_instant_in_contact(kind, gear,
                                                                             eccentricity_m):
    """The eccentricities shift the contact's ends once per revolution (by up to
    (e1 + e2) / sin(alpha)), so with 0.1 module on the other gear the limit is lower
    (sun-planet: 0.70 and 0.64 against 0.82 and 0.76): just below it the tables over the
    hunting period have a pair in contact at every sample (the planet-ring with the largest
    eccentricity its contact ratio of 1.94 allows); the eccentricity-free limit, which let a
    gap of 24 samples open there (an outside review: back-flank impacts of 26 kN), is refused
    naming the eccentricities. The planet-ring's driving tooth can lose its whole addendum,
    and so can any tooth of a pair of contact ratio 2 or more."""
    other = "eccentricity_driven_m" if gear == "driving" else "eccentricity_driving_m"
    cfg = config(kind, **{other: eccentricity_m})
    pair = GearPair.from_config(cfg)
    limit = F.max_breakage_ratio(pair, gear, eccentricity_m)
    assert limit < F.max_breakage_ratio(pair, gear) - 0.04
    for tooth in (2, 7):
        _, table = build(params.updated(cfg, {"breakage_gear": gear, "breakage_tooth": tooth,
                                             "breakage_ratio": 0.999 * limit}))
        assert np.min(table.stiffness_n_per_m) > 1e8, np.min(table.stiffness_n_per_m)
    with pytest.raises(ParameterError, match=r"'breakage_ratio'.*with the eccentricities' "):
        build(params.updated(cfg, {"breakage_gear": gear, "breakage_tooth": 2,
                                   "breakage_ratio": F.max_breakage_ratio(pair, gear)}))
    assert F.max_breakage_ratio(GearPair.from_config(config("internal")), "driving") == 1.0
    # a contact ratio of 2 or more: the pair ahead still touches over the lost stretch (a
    # whole addendum was refused as 'after the pair ahead has left', an outside review)
    wide = GearPair.from_config(config("internal", teeth_planet=60, teeth_ring=81))
    assert wide.contact_ratio > 2 and F.max_breakage_ratio(wide, "driven") == 1.0

def test_an_eccentricity_whose_early_entry_overlaps_the_leaving_pair_is_refused():
    """The planet-ring pair's contact ratio 1.94 leaves 0.06 base pitches (0.57 mm) between one
    pair's exit and the entry after next. The contact shift moves them by u2 - u1: its largest
    value over a revolution, sampled from faults.eccentric_contact_shift_m, reaches that gap at
    faults.eccentric_overlap_m (0.195 mm), the sum of both eccentricities refused from there
    (the table's samples missed the brief overlaps up to 0.197 mm); just below it, both gears
    eccentric, the table builds."""
    pair = GearPair.from_config(config("internal"))
    limit = F.eccentric_overlap_m(pair)
    theta = np.linspace(0.0, 2 * math.pi, 20001)
    for gear in (1, 2):
        u1, u2 = F.eccentric_contact_shift_m(pair, *F.eccentric_offset_m(pair, gear, limit, 0.3,
                                                                          theta))
        gap = pair.max_pairs * pair.base_pitch_m - pair.path_of_contact_m
        assert np.max(u2 - u1) == pytest.approx(gap, rel=1e-6)
    assert limit == pytest.approx(1.949e-4, rel=1e-3)
    for name in ("eccentricity_driving_m", "eccentricity_driven_m"):
        with pytest.raises(ParameterError, match=rf"'{name}' = 0.0001951 .* < 0.000194904 m"):
            build(config("internal", **{name: 1.951e-4}))
    build(config("internal", eccentricity_driving_m=0.6 * limit,
                 eccentricity_driven_m=0.399 * limit))
