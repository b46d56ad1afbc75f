"""ISO 1328-1:2013 flank tolerances and the per-tooth deviations drawn within them.

Reference values: ISO 1328-1:1995 tabulated its tolerances per interval of reference diameter
and module, computed at the intervals' geometric means (d = sqrt(50 x 125) mm, m = sqrt(2 x
3.5) mm for the interval 50 < d <= 125 mm, 2 < m <= 3.5 mm that holds both the sun, d = 60.8 mm,
and the planet, d = 99.2 mm, m = 3.2 mm). Its class-5 values there: f_pt = 6.0 um, F_p = 19 um,
F_alpha = 8.0 um, f_Halpha = 5.0 um. The 2013 edition refitted the formulae; for this interval
they agree with the 1995 table within a few per cent (its profile form tolerance f_falpha moved
by ~8 %, and its single pitch tolerance for smaller gears, 20 < d <= 50 mm, by ~10 %: neither is
compared). These table values are quoted from the 1995 edition as we know it (the standard's
text was not available here to re-read).
"""

import math

import numpy as np
import pytest

from gear_vibration_sim import params
from gear_vibration_sim.accuracy import FlankTolerances, ToothDeviations, draw_deviations
from gear_vibration_sim.errors import ParameterError
from gear_vibration_sim.geometry import GearPair

UM = 1e-6


@pytest.fixture(scope="module")
def pair():
    return GearPair.from_config(params.defaults())


def test_class_5_tolerances_agree_with_the_1995_table():
    table = {"single_pitch_m": 6.0, "cumulative_pitch_m": 19, "total_profile_m": 8.0,
             "profile_slope_m": 5.0}
    d, m = math.sqrt(50 * 125) * 1e-3, math.sqrt(2 * 3.5) * 1e-3
    tol = FlankTolerances.of(5, d, m, rounded=False)
    for name, value_um in table.items():
        assert getattr(tol, name) == pytest.approx(value_um * UM, rel=0.05), name


def test_class_step_is_sqrt_2_and_values_are_rounded_as_the_standard_rounds():
    d, m = 60.8e-3, 3.2e-3
    five = FlankTolerances.of(5, d, m, rounded=False)
    for grade in range(1, 12):
        tol = FlankTolerances.of(grade, d, m, rounded=False)
        assert tol.single_pitch_m == pytest.approx(five.single_pitch_m * 2 ** ((grade - 5) / 2))
        assert tol.total_profile_m == pytest.approx(math.hypot(tol.profile_slope_m,
                                                               tol.profile_form_m))
        rounded = FlankTolerances.of(grade, d, m)
        for raw, value in zip(vars(tol).values(), vars(rounded).values(), strict=True):
            um = value / UM
            step = 1.0 if um > 10 else 0.5 if um >= 5 else 0.1
            assert abs(value - raw) <= step * UM / 2 + 1e-15
            assert um / step == pytest.approx(round(um / step), abs=1e-9)
    # the sun, class 5: 0.0608 + 1.28 + 5 = 6.34 um -> 6.5 um
    assert FlankTolerances.of(5, d, m).single_pitch_m == pytest.approx(6.5 * UM)


@pytest.mark.parametrize(("teeth", "grade", "expected_um"), [
    (19, 5, (6.5, 19, 5.5, 7.0, 8.5)),     # 6.3408, 18.650, 5.3408, 6.76, 8.6152
    (31, 1, (1.6, 5.0, 1.3, 1.7, 2.2)),    # 1.5948, 4.9791, 1.3448, 1.69, 2.1598
    (31, 11, (51, 159, 43, 54, 69)),       # 51.034, 159.33, 43.034, 54.08, 69.113
    (81, 8, (18, 67, 16, 19, 25))])        # 18.496, 66.788, 15.667, 19.120, 24.719
def test_tolerances_are_the_standards_for_table_1s_gears(teeth, grade, expected_um):
    """f_pT, F_pT, f_HaT, f_faT, F_aT of module 3.2 mm, d = 3.2 z mm, worked by hand from
    ISO 1328-1:2013 clause 5.3 (unrounded in the comments, then rounded as the standard
    rounds): each coefficient shows (0.5 m_n for 0.7 m_n in F_pT made the sun's 18, a
    missing 0.001 d in f_HaT the planet's class 11 42)."""
    tol = FlankTolerances.of(grade, teeth * 3.2e-3, 3.2e-3)
    values = (tol.single_pitch_m, tol.cumulative_pitch_m, tol.profile_slope_m,
              tol.profile_form_m, tol.total_profile_m)
    np.testing.assert_allclose(np.array(values) / UM, expected_um, rtol=0, atol=1e-9)


@pytest.mark.parametrize("grade", [-1, 12])
def test_grades_outside_the_standard_are_refused(grade):
    with pytest.raises(ParameterError, match="accuracy_grade"):
        FlankTolerances.of(grade, 60.8e-3, 3.2e-3)


@pytest.mark.parametrize(("diameter_m", "module_m"), [(3.6e-3, 0.3e-3), (2e-3, 1e-3),
                                                      (20.0, 80e-3)])
def test_a_class_for_a_gear_outside_the_standards_scope_is_refused(diameter_m, module_m):
    with pytest.raises(ParameterError, match="ISO 1328-1:2013 tolerances cover modules"):
        FlankTolerances.of(5, diameter_m, module_m)
    FlankTolerances.of(5, 5e-3, 0.5e-3)               # its ends belong to it


def test_the_scope_is_checked_with_the_faults_before_a_run_starts():
    """integrate.check_run (what dataset and record --sweep run before the first file) checks
    the faults against the gears: a class for a 0.4 mm module is refused there, not in each
    run's worker (an outside review)."""
    from gear_vibration_sim.faults import Faults
    from gear_vibration_sim.integrate import check_run

    cfg = params.updated(params.defaults(), {"module_m": 0.4e-3, "accuracy_grade": 5,
                                             "internal_steps_per_sample": 12})
    with pytest.raises(ParameterError, match="ISO 1328-1:2013 tolerances cover modules"):
        Faults.from_config(cfg).checked(GearPair.from_config(cfg))
    with pytest.raises(ParameterError, match="accuracy_grade"):
        check_run(cfg)


def test_the_scope_is_that_of_the_graded_gears_alone():
    """accuracy_gear: a ring of 400 teeth of module 50 mm (20 m, beyond ISO 1328-1's scope)
    left perfect, its 31-tooth planet graded: checked and built; graded too, refused naming
    the grade (before, the check passed and the table build refused it, an outside review)."""
    from gear_vibration_sim.faults import Faults
    from gear_vibration_sim.mesh import RevolutionMesh

    cfg = params.updated(params.defaults(), {"pair": "internal", "module_m": 0.05,
                                             "teeth_ring": 400, "accuracy_grade": 5,
                                             "accuracy_gear": "driving"})
    pair = GearPair.from_config(cfg)
    Faults.from_config(cfg).checked(pair)
    assert RevolutionMesh.build(pair, cfg).cycles == pair.teeth_1
    both = params.updated(cfg, {"accuracy_gear": "both"})
    with pytest.raises(ParameterError, match="accuracy_grade"):
        Faults.from_config(both).checked(pair)


def test_grade_0_is_the_perfect_gear(pair):
    for gear, z in zip(draw_deviations(pair, 0, 123), (19, 31), strict=True):
        assert gear.pitch_m.shape == (z,) and not gear.pitch_m.any()
        assert not gear.profile_slope_m.any()


@pytest.mark.parametrize("grade", [1, 6, 11])
def test_draws_lie_within_the_tolerances_and_close_around_the_circle(pair, grade):
    for seed in range(20):
        drawn = draw_deviations(pair, grade, seed)
        for gear, z in zip(drawn, (pair.teeth_1, pair.teeth_2), strict=True):
            tol = FlankTolerances.of(grade, z * pair.module_m, pair.module_m)
            assert np.all(np.abs(gear.pitch_m) <= tol.single_pitch_m * (1 + 1e-12))
            assert np.ptp(np.cumsum(gear.pitch_m)) <= tol.cumulative_pitch_m * (1 + 1e-12)
            assert abs(gear.pitch_m.sum()) < 1e-12 * tol.single_pitch_m * z
            assert np.all(np.abs(gear.profile_slope_m) <= tol.profile_slope_m)
            # uniform draws use the tolerance, not a sliver of it
            assert np.abs(gear.profile_slope_m).max() > 0.5 * tol.profile_slope_m
            assert np.abs(gear.pitch_m).max() > 0.3 * tol.single_pitch_m
            # the flanks' positions: each pitch is the step from one flank to the next
            # (ISO 1328-1's single pitch deviation), their range the cumulative deviation F_p
            # (a longer pitch sets the flank back: later contact on the driving gear, whose
            # flank leads, earlier on the driven one, whose flank trails)
            step = gear.position_m - np.roll(gear.position_m, 1)
            sign = 1.0 if gear.driven else -1.0
            np.testing.assert_allclose(step, sign * gear.pitch_m,
                                       atol=1e-12 * tol.single_pitch_m)
            assert np.ptp(gear.position_m) <= tol.cumulative_pitch_m * (1 + 1e-12)
            assert abs(gear.position_m.mean()) < 1e-12 * tol.single_pitch_m


def test_draws_are_reproducible_with_the_seed(pair):
    a, b, c = (draw_deviations(pair, 6, seed) for seed in (7, 7, 8))
    for x, y, w in zip(a, b, c, strict=True):
        np.testing.assert_array_equal(x.pitch_m, y.pitch_m)
        np.testing.assert_array_equal(x.profile_slope_m, y.profile_slope_m)
        assert not np.array_equal(x.pitch_m, w.pitch_m)


def test_profile_deviation_is_position_plus_linear_slope():
    # pitches +1 um (tooth 2 -> 0), -3 um (0 -> 1), +2 um (1 -> 2): running positions -1, 2, 0
    # um behind tooth 0's pitch, mean 1/3 um removed
    dev = ToothDeviations(np.array([1e-6, -3e-6, 2e-6]), np.array([4e-6, 3e-6, 0.0]))
    np.testing.assert_allclose(dev.position_m, np.array([-1, 2, 0]) * 1e-6 - 1e-6 / 3)
    s = np.array([-7e-3, 0.0, 7e-3])
    p1 = 2e-6 - 1e-6 / 3
    np.testing.assert_allclose(dev.profile_deviation_m(1, s, -7e-3, 7e-3),
                               [p1 - 1.5e-6, p1, p1 + 1.5e-6])
