"""Tests of the `figures` and `response` subcommands and of the config/paper presets.

One `figures --quick` run (module fixture) gives the PNGs, the report and the measured findings;
the tests check the files and that the presets reproduce the paper's stated findings where the
report says they do (w_m = 1.0 periodic, 1.4 and 1.5 chaotic by the largest Lyapunov exponent;
amplitude rising with D at w_m = 0.7) and the one it says they do not (friction).
"""

import re
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from gear_vibration_sim import params
from gear_vibration_sim.analysis import response
from gear_vibration_sim.analysis.response import ResponseSettings, dynamic_response
from gear_vibration_sim.cli import figures, main
from gear_vibration_sim.cli.response import CSV_COLUMNS
from gear_vibration_sim.model import P_VELOCITY, P

ROOT = Path(__file__).resolve().parents[1]
PRESETS = ROOT / "config" / "paper"

EXPECTED = (
    [f"fig02{c}" for c in "abcd"] + [f"fig03{c}" for c in "abc"]
    + ["fig07a", "fig07b", "fig08a", "fig08b", "fig09"]
    + [f"fig10{c}" for c in "abc"] + [f"fig11{c}" for c in "abc"]
    + ["fig13a", "fig13b", "fig14"]
    + [f"fig{n}{c}" for n in range(15, 21) for c in "abcd"]
    + ["fig21a", "fig21b", "fig22"]
    + [f"fig{n}{c}" for n in range(23, 27) for c in "abcd"])
"""One PNG per panel of Figs. 2, 3, 7-11 and 13-26 (issue 3)."""


def png_size(path):
    data = Path(path).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    assert data[12:16] == b"IHDR", path
    return struct.unpack(">II", data[16:24])


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("figures")
    doc = out / "report.md"
    proc = subprocess.run([sys.executable, "-m", "gear_vibration_sim", "figures", "--quick",
                           "--out", str(out), "--doc", str(doc)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    findings = dict(line.split("=", 1) for line in proc.stdout.split())
    return out, doc, {k: float(v) for k, v in findings.items()}


def test_every_panel_is_a_png(quick_run):
    out, _, _ = quick_run
    written = sorted(p.stem for p in out.glob("*.png"))
    assert written == sorted(EXPECTED)
    for name in EXPECTED:
        w, h = png_size(out / f"{name}.png")
        assert w >= 400 and h >= 300, name


def test_report_links_every_panel_and_every_figure(quick_run):
    out, doc, _ = quick_run
    text = doc.read_text(encoding="utf-8")
    links = re.findall(r"!\[[^]]*\]\(([^)]+)\)", text)
    assert sorted(Path(link).stem for link in links) == sorted(EXPECTED)
    assert all((doc.parent / link).is_file() for link in links)
    numbers = [int(n) for n in re.findall(r"^## Fig\. (\d+):", text, flags=re.M)]
    assert numbers == [2, 3, 7, 8, 9, 10, 11] + list(range(13, 27))
    for preset in re.findall(r"\]\(([^)]+\.yaml)\)", text):
        assert (doc.parent / preset).is_file(), preset


def test_excitation_frequency_findings_hold(quick_run):
    """Figs. 15-17: w_m = 1.0 periodic, 1.4 and 1.5 chaotic (largest Lyapunov exponent)."""
    _, doc, f = quick_run
    assert f["lyapunov_w1"] < -figures.CHAOS_THRESHOLD
    assert f["period_w1"] >= 1
    assert f["lyapunov_w1.4"] > 5 * figures.CHAOS_THRESHOLD
    assert f["lyapunov_w1.5"] > 5 * figures.CHAOS_THRESHOLD
    assert f["period_w1.4"] == 0 and f["period_w1.5"] == 0
    text = doc.read_text(encoding="utf-8")
    for w in ("1", "1.4", "1.5"):
        section = text.split(f"## Fig. {15 + ['1', '1.4', '1.5'].index(w)}:")[1].split("## ")[0]
        assert "- matches: Paper:" in section


def test_amplitude_rises_with_fractal_dimension(quick_run):
    """Figs. 18-20: the amplitude at w_m = 0.7 rises with D (paper 1.135 -> 1.183 -> 1.187)."""
    _, _, f = quick_run
    a12, a15, a19 = f["amplitude_d1.2"], f["amplitude_d1.5"], f["amplitude_d1.9"]
    assert a12 < a15 <= a19
    # the same magnitude as the paper's (p over the half backlash, mean force 0.1) ...
    assert 1.1 < a12 < 1.25
    # ... but a far smaller rise than its 4.6 %, as the report says
    assert a19 / a12 - 1 < 0.01


def test_friction_does_not_enlarge_the_response_as_the_report_says(quick_run):
    """Figs. 23-26: with friction driven by the dynamic mesh force, μ = 0.04 slightly *reduces*
    the peak-to-peak p at w_m = 0.65 (periodic): the paper's finding is not reproduced, and the
    report must say so rather than claim it."""
    _, doc, f = quick_run
    p0, p4 = f["peak_to_peak_w0.65_mu0"], f["peak_to_peak_w0.65_mu0.04"]
    assert p4 < p0
    assert p0 - p4 < 0.05 * p0     # the friction gain is ~1.5 %: a small effect
    text = doc.read_text(encoding="utf-8")
    fig24 = text.split("## Fig. 24:")[1].split("## ")[0]
    assert "- differs: Peak-to-peak p:" in fig24
    # the sign belongs to the pair's friction gain: the planet-ring pair's response grows
    assert f["internal_peak_to_peak_w0.65_mu0.04"] > f["internal_peak_to_peak_w0.65_mu0"]


def test_figures_refuses_a_missing_preset_folder(tmp_path, capsys):
    rc = main(["figures", "--out", str(tmp_path / "o"), "--doc", str(tmp_path / "d.md"),
               "--presets", str(tmp_path / "nowhere")])
    assert rc == 2
    assert "--presets" in capsys.readouterr().err
    assert not (tmp_path / "d.md").exists()


# --- presets -----------------------------------------------------------------------------------

@pytest.mark.parametrize("path", sorted(PRESETS.glob("*.yaml")), ids=lambda p: p.name)
def test_presets_are_node_params_files(path):
    doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    assert list(doc) == [params.NODE_NAME] and list(doc[params.NODE_NAME]) == ["ros__parameters"]
    assert params.load_yaml(path)            # types every value by the schema
    params.resolve(path)                     # and checks their ranges


def test_default_presets_is_the_source_tree():
    assert figures.default_presets() == PRESETS
    used = {figures.SURFACE, figures.STIFFNESS, figures.FRICTION, figures.EXCITATION,
            figures.FRACTAL, figures.FRICTION_DYN}
    assert used == {p.name for p in PRESETS.glob("*.yaml")}


# --- response ----------------------------------------------------------------------------------

def test_response_cli_writes_plot_and_csv(tmp_path, capsys):
    png, csv = tmp_path / "r.png", tmp_path / "r.csv"
    rc = main(["response", "--params", str(PRESETS / figures.EXCITATION), "--set",
               "excitation_frequency=1.0", "--periods", "40", "--plot", str(png),
               "--out", str(csv)])
    assert rc == 0
    summary = dict(kv.split("=") for kv in capsys.readouterr().out.split())
    assert summary["excitation_frequency"] == "1" and int(summary["period"]) >= 1
    assert png_size(png) == (900, 660)
    header = csv.read_text().splitlines()[0]
    assert header == ",".join(CSV_COLUMNS)
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert data.shape == (40 * ResponseSettings().steps_per_period, len(CSV_COLUMNS))
    # equal time steps of one forcing period / steps_per_period
    np.testing.assert_allclose(np.diff(data[:, 0]), 2 * np.pi / 128, rtol=1e-6)
    peak = data[:, 5].max()           # printed to 6 significant digits (%g)
    assert float(summary["dte_max"]) == pytest.approx(peak, abs=5e-6 * 10 ** np.floor(
        np.log10(abs(peak))))


def test_response_is_periodic_with_the_period_of_its_section():
    """A period-n response repeats after n forcing periods: check it on the raw samples."""
    cfg = params.resolve(PRESETS / figures.EXCITATION)
    r = dynamic_response(cfg, ResponseSettings(record_periods=40))
    n = r.motion.period
    assert n >= 1
    spp = ResponseSettings().steps_per_period
    np.testing.assert_allclose(r.dte[n * spp:], r.dte[:-n * spp], atol=1e-5)
    # the spectrum's largest line sits on a multiple of the mesh frequency / n
    mesh_hz = r.excitation_frequency / (2 * np.pi)
    peak = r.spectrum.frequency[np.argmax(r.spectrum.amplitude)] / mesh_hz
    assert abs(peak * n - round(peak * n)) < 0.05


def test_a_cracked_gear_repeats_once_per_revolution_of_the_cracked_gear():
    """A crack on one tooth of the 19-tooth driving gear: the forcing period is that gear's
    revolution (19 mesh periods), the response is period-1 in it and, on the raw samples,
    repeats after one revolution (to 1e-9 of its amplitude) but not after one mesh period,
    where the cracked tooth's passage differs from its neighbour's.
    """
    cfg = params.updated(params.defaults(), {"crack_depth_m": 1e-3})
    r = dynamic_response(cfg, ResponseSettings(record_periods=20))
    assert (r.forcing_cycles, r.motion.kind, len(r.section)) == (19, "period-1", 20)
    mesh, revolution = r.steps_per_period, 19 * r.steps_per_period
    assert np.max(np.abs(r.dte[revolution:] - r.dte[:-revolution])) < 1e-9 * r.amplitude
    assert np.max(np.abs(r.dte[mesh:] - r.dte[:-mesh])) > 1e-3 * r.amplitude
    np.testing.assert_array_equal(r.section[-1], r.states[-1, [P, P_VELOCITY]])


def test_a_time_history_shorter_than_the_record_keeps_every_section_point(monkeypatch):
    """With the time history capped below the record (``MAX_HISTORY_STEPS``: the hunting
    period's 589 mesh periods need it), the section's early points come from a run recording
    only them: the section equals the uncapped run's, and the history is its last periods.
    """
    cfg = params.updated(params.defaults(), {"crack_depth_m": 1e-3})
    settings = ResponseSettings(record_periods=20)
    whole = dynamic_response(cfg, settings)
    revolution = 19 * whole.steps_per_period
    monkeypatch.setattr(response, "MAX_HISTORY_STEPS", 2 * revolution)
    capped = dynamic_response(cfg, settings)
    np.testing.assert_array_equal(capped.section, whole.section)
    assert len(capped.states) == 2 * revolution
    np.testing.assert_array_equal(capped.states, whole.states[-2 * revolution:])
    np.testing.assert_array_equal(capped.tau, whole.tau[-2 * revolution:])


def test_response_refuses_bad_values_and_writes_nothing(tmp_path, capsys):
    png = tmp_path / "r.png"
    rc = main(["response", "--params", str(PRESETS / figures.EXCITATION), "--set",
               "excitation_frequency=-1", "--plot", str(png)])
    assert rc == 2 and not png.exists()
    assert "excitation_frequency" in capsys.readouterr().err
    # a dimensionless value on the physical parameter set would be ignored: refused
    rc = main(["response", "--set", "excitation_frequency=1.4", "--plot", str(png)])
    assert rc == 2 and not png.exists()
    assert "parameter_set=dimensionless" in capsys.readouterr().err


def test_committed_report_links_exist():
    """docs/paper_reproduction.md as committed links only pictures that are committed too."""
    doc = ROOT / "docs" / "paper_reproduction.md"
    links = re.findall(r"!\[[^]]*\]\(([^)]+)\)", doc.read_text(encoding="utf-8"))
    assert sorted(Path(link).stem for link in links) == sorted(EXPECTED)
    missing = [link for link in links if not (doc.parent / link).is_file()]
    assert not missing
    total = sum((doc.parent / link).stat().st_size for link in links)
    assert total < 5_000_000


def test_response_lyapunov_agrees_with_the_sweep(quick_run, capsys):
    """The exponent of `response --lyapunov` (from the end of its own record, 300 periods) and
    the findings' sweep (restarted, its own averaging) estimate the same attractor's exponent."""
    _, _, f = quick_run
    for w, key, rtol in (("1.0", "lyapunov_w1", 0.05), ("1.4", "lyapunov_w1.4", 0.25)):
        rc = main(["response", "--params", str(PRESETS / figures.EXCITATION), "--set",
                   f"excitation_frequency={w}", "--lyapunov"])
        assert rc == 0
        summary = dict(kv.split("=") for kv in capsys.readouterr().out.split())
        assert float(summary["lyapunov"]) == pytest.approx(f[key], rel=rtol)
        assert (summary["motion"] == "chaotic") == (f[key] > 0)


def test_key_findings_verdicts_follow_the_numbers():
    f = {"lyapunov_w1": -0.01, "period_w1": 1, "lyapunov_w1.4": 0.001, "period_w1.4": 0,
         "lyapunov_w1.5": 0.03, "period_w1.5": 0,
         "amplitude_d1.2": 1.0, "amplitude_d1.5": 1.1, "amplitude_d1.9": 1.05,
         "peak_to_peak_w0.65_mu0": 1.0, "peak_to_peak_w0.65_mu0.04": 1.2}
    rows = {r.split("|")[1].strip(): r.split("|")[4].strip()
            for r in figures.key_findings(f)[2:] if r}
    assert rows["w_m = 1.0 periodic (Fig. 15)"] == "holds"
    assert rows["w_m = 1.4 chaotic (Fig. 16)"] == "does not hold"   # below the threshold
    assert rows["w_m = 1.5 chaotic (Fig. 17)"] == "holds"
    assert rows["amplitude rises with D at w_m = 0.7 (Figs. 18-20)"].startswith("does not hold")
    assert rows["μ = 0.04 enlarges the response at w_m = 0.65 (Figs. 23-24)"] == "holds"
    assert not any("1.284" in r for r in rows)   # absent findings give no row
    assert figures.key_findings({}) == []
    tiny = {"amplitude_d1.2": 1.0, "amplitude_d1.5": 1.0001, "amplitude_d1.9": 1.0002}
    (row,) = [r for r in figures.key_findings(tiny) if "amplitude" in r]
    assert "| no measurable change (size:" in row
    # chaotic shares 1 point apart: within the integration's reach (the step split moved them
    # by 1.5 points); 3 points apart: a verdict
    shares = {"fig21_chaotic_share_mu0": 0.274, "fig21_chaotic_share_mu004": 0.284,
              "fig13_chaotic_share_d0": 0.36, "fig13_chaotic_share_d12": 0.33}
    rows = {r.split("|")[1].strip(): r.split("|")[4].strip()
            for r in figures.key_findings(shares)[2:] if r}
    assert rows["μ = 0.04 enlarges the chaotic regions (Fig. 21)"] == "no measurable change"
    assert rows["D = 1.2 weakens chaos (Fig. 13)"] == "holds"


def test_only_one_group_writes_its_panels_and_no_default_report(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["figures", "--out", "o", "--only", "surface", "--quick"]) == 0
    assert sorted(p.stem for p in (tmp_path / "o").glob("*.png")) == \
        [f"fig02{c}" for c in "abcd"] + [f"fig03{c}" for c in "abc"]
    assert not (tmp_path / "docs").exists()     # a partial run leaves the report alone
