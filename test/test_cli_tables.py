"""``gear-vibration-sim surface`` and ``tvms``: columns, values, options, refusals."""

import numpy as np
import pytest

from gear_vibration_sim import params
from gear_vibration_sim.cli import main
from gear_vibration_sim.geometry import GearPair
from gear_vibration_sim.stiffness import mesh_stiffness
from gear_vibration_sim.surface import wm_profile


def read_csv(path):
    header = path.read_text().splitlines()[0].split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def test_surface_writes_the_profile(tmp_path):
    out = tmp_path / "z.csv"
    assert main(["surface", "--fractal-dimension", "1.3", "--roughness", "1e-9",
                 "--length", "5e-4", "--points", "257", "--out", str(out)]) == 0
    header, data = read_csv(out)
    assert header == ["x_m", "z_m"] and data.shape == (257, 2)
    np.testing.assert_allclose(data[:, 0], np.linspace(0, 5e-4, 257))
    cutoff = params.defaults()["fractal_cutoff_length_m"]
    np.testing.assert_allclose(data[:, 1], wm_profile(data[:, 0], 1.3, 1e-9, 5e-4, cutoff),
                               rtol=1e-8, atol=1e-18)


def test_surface_zero_dimension_and_set_option(tmp_path):
    out = tmp_path / "z.csv"
    assert main(["surface", "--set", "fractal_dimension=0", "--points", "11",
                 "--out", str(out)]) == 0
    _, data = read_csv(out)
    np.testing.assert_array_equal(data[:, 1], 0.0)


@pytest.mark.parametrize("argv, name", [
    (["surface", "--fractal-dimension", "2.2"], "fractal_dimension"),
    (["surface", "--roughness", "-1"], "fractal_roughness_m"),
    (["surface", "--points", "1"], "--points"),
    (["surface", "--length", "1e-7"], "fractal_sampling_length_m"),
    (["surface", "--length", "2e-6"], "fractal_cutoff_length_m"),
    (["tvms", "--fractal-dimension", "1.0"], "fractal_dimension"),
    (["tvms", "--points", "10"], "stiffness_table_points"),
    (["tvms", "--set", "teeth_sun=7"], "teeth_sun"),
    (["tvms", "--plot-suffix", ".jpgx"], "--plot"),
    (["tvms", "--out-suffix", ".txt"], "--out"),
    (["surface", "--out-suffix", ".txt"], "--out"),
    (["friction", "--out-suffix", ".txt"], "--out"),
])
def test_bad_values_exit_2_naming_the_parameter_and_write_nothing(tmp_path, capsys, argv,
                                                                   name):
    out, png = tmp_path / "x.csv", tmp_path / "x.png"
    if argv[1] == "--plot-suffix":
        argv, png = argv[:1], png.with_suffix(argv[2])
    elif argv[1] == "--out-suffix":
        argv, out = argv[:1], out.with_suffix(argv[2])
    plot = ["--plot", str(png)] if argv[0] == "tvms" else []
    assert main([*argv, "--out", str(out), *plot]) == 2
    err = capsys.readouterr().err
    assert name in err and "not allowed" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("kind", ["external", "internal"])
def test_tvms_writes_the_table_of_the_library(tmp_path, kind):
    out = tmp_path / "k.csv"
    assert main(["tvms", "--pair", kind, "--fractal-dimension", "1.4", "--points", "512",
                 "--out", str(out)]) == 0
    header, data = read_csv(out)
    assert header == ["mesh_phase", "stiffness_n_per_m"] and data.shape == (512, 2)
    assert data[0, 0] == 0 and data[-1, 0] < 1
    cfg = params.updated(params.defaults(), {"pair": kind, "fractal_dimension": 1.4,
                                             "stiffness_table_points": 512})
    table = mesh_stiffness(GearPair.from_config(cfg), cfg)
    np.testing.assert_allclose(data[:, 1], table.stiffness_n_per_m, rtol=1e-9)


def test_tvms_plot_is_a_png(tmp_path):
    out, png = tmp_path / "k.csv", tmp_path / "k.png"
    assert main(["tvms", "--points", "256", "--out", str(out), "--plot", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["k.csv", "k.png"]


def test_tvms_revolution_writes_the_faulty_stiffness_over_one_turn(tmp_path):
    out = tmp_path / "k.csv"
    sets = ["--set", "crack_depth_m=0.002", "--set", "crack_tooth=3", "--set",
            "fractal_dimension=0"]
    assert main(["tvms", "--revolution", "driving", "--points", "128", *sets,
                 "--out", str(out)]) == 0
    header, data = read_csv(out)
    cfg = params.updated(params.defaults(), {"crack_depth_m": 2e-3, "crack_tooth": 3,
                                             "fractal_dimension": 0,
                                             "stiffness_table_points": 128})
    pair = GearPair.from_config(cfg)
    assert header == ["driving_angle_rad", "stiffness_n_per_m", "deviation_m"]
    assert data.shape == (pair.teeth_1 * 128, 3)
    assert not np.any(data[:, 2])                  # a crack moves no flank
    np.testing.assert_allclose(data[:, 0], 2 * np.pi * np.arange(data.shape[0]) / data.shape[0],
                               rtol=1e-9)
    healthy = mesh_stiffness(pair, cfg).stiffness_n_per_m
    cycles = data[:, 1].reshape(pair.teeth_1, 128)
    differs = [c for c in range(pair.teeth_1)
               if not np.allclose(cycles[c], healthy, rtol=1e-9)]
    assert differs == [3, 4]   # tooth 3 enters in cycle 3 and leads the contact in cycle 4
    # over a turn of the driven gear (31 cycles) the cracked driving tooth meshes twice
    assert main(["tvms", "--revolution", "driven", "--points", "128", *sets,
                 "--out", str(out)]) == 0
    header, data = read_csv(out)
    assert header == ["driven_angle_rad", "stiffness_n_per_m", "deviation_m"]
    assert data.shape == (pair.teeth_2 * 128, 3)
    cycles = data[:, 1].reshape(pair.teeth_2, 128)
    differs = [c for c in range(pair.teeth_2)
               if not np.allclose(cycles[c], healthy, rtol=1e-9)]
    assert differs == [3, 4, 22, 23]


def test_tvms_revolution_writes_the_deviation_of_a_worn_gear(tmp_path, capsys):
    """Wear moves the flanks and leaves the stiffness alone (docs/faults.md, "Wear"): the
    stiffness column is the healthy pair's, and ``deviation_m`` is the worn flank's -h, the same
    on every tooth, ≤ 0, and 0 at the pitch point (no sliding there: Archard's depth goes with
    the specific sliding), where one pair carries the load alone (Table 1: contact ratio 1.6).
    A fault on the driving gear alone repeats with its revolution: no note."""
    out = tmp_path / "k.csv"
    assert main(["tvms", "--revolution", "driving", "--points", "128", "--set",
                 "wear_depth_driving_m=1e-5", "--out", str(out)]) == 0
    assert "note" not in capsys.readouterr().err
    _, data = read_csv(out)
    cfg = params.updated(params.defaults(), {"stiffness_table_points": 128})
    pair = GearPair.from_config(cfg)
    healthy = mesh_stiffness(pair, cfg).stiffness_n_per_m
    np.testing.assert_allclose(data[:, 1], np.tile(healthy, pair.teeth_1), rtol=1e-9)
    cycles = data[:, 2].reshape(pair.teeth_1, 128)          # CSV: 10 significant digits
    np.testing.assert_allclose(cycles, np.tile(cycles[0], (pair.teeth_1, 1)), rtol=1e-9,
                               atol=1e-18)
    assert np.all(cycles <= 0) and -1e-5 <= cycles.min() < -2e-6
    pitch = -pair.s_start_m / pair.base_pitch_m * 128       # the pitch point's sample
    assert abs(cycles[0, round(pitch)]) < 0.02 * abs(cycles.min())


def test_tvms_revolution_notes_a_fault_of_the_other_gear(tmp_path, capsys):
    """A cracked driven tooth meets the driving teeth alike only every z2 = 31 driving
    revolutions (hunting period 589 mesh cycles): the one revolution written is the first,
    and stderr says so."""
    out = tmp_path / "k.csv"
    assert main(["tvms", "--revolution", "driving", "--points", "64", "--set",
                 "crack_gear=driven", "--set", "crack_depth_m=0.001", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "note" in err and "every 31 revolutions" in err and "589 mesh cycles" in err
    assert out.exists()


def test_tvms_revolution_plot_is_a_png(tmp_path):
    out, png = tmp_path / "k.csv", tmp_path / "k.png"
    assert main(["tvms", "--revolution", "driven", "--points", "64", "--set",
                 "breakage_ratio=0.5", "--out", str(out), "--plot", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("argv, name", [
    (["tvms", "--set", "crack_depth_m=0.001"], "crack_depth_m"),
    (["tvms", "--revolution", "driving", "--set", "crack_tooth=19", "--set",
      "crack_depth_m=0.001"], "crack_tooth"),
    (["tvms", "--revolution", "driven", "--set", "spall_width_ratio=1"], "spall_width_ratio"),
    # it wrote the potential-energy table, faults and all, which simulate refuses to run
    (["tvms", "--revolution", "driven", "--set", "stiffness_model=sinusoidal", "--set",
      "crack_depth_m=0.001"], "stiffness_model"),
    (["tvms", "--set", "stiffness_model=sinusoidal"], "stiffness_model"),
])
def test_fault_parameters_where_they_do_nothing_or_do_not_fit_exit_2(tmp_path, capsys, argv,
                                                                     name):
    out = tmp_path / "x.csv"
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert name in err and "not allowed" in err
    assert list(tmp_path.iterdir()) == []


def test_revolution_deviation_is_the_approach_the_pairs_share():
    """``cli.tvms.revolution_stiffness``'s S/k: with only the driving gear eccentric every pair
    in contact has the same deviation, the approach e sin(theta1 + phase + alpha), so S/k is
    that sine wherever a pair touches; with perfect teeth and no eccentricity it is 0."""
    import math

    from gear_vibration_sim.cli.tvms import revolution_stiffness

    cfg = params.updated(params.defaults(), {"eccentricity_driving_m": 2e-5,
                                             "eccentricity_phase_driving_deg": 30.0,
                                             "stiffness_table_points": 256})
    pair = GearPair.from_config(cfg)
    angle, k, _, deviation = revolution_stiffness(pair, cfg, "driving")
    approach = 2e-5 * np.sin(angle + math.radians(30.0) + pair.operating_pressure_angle_rad)
    assert np.all(k > 0) and angle.size == pair.teeth_1 * 256
    np.testing.assert_allclose(deviation, approach, rtol=0, atol=1e-12)
    healthy = params.updated(cfg, {"eccentricity_driving_m": 0.0})
    assert not np.any(revolution_stiffness(pair, healthy, "driving")[3])
