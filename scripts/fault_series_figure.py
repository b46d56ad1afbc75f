"""The faults issue's severity series as a pipeline sees them: FM4, NA4 and sidebands.

Draws docs/images/fault_series.png (docs/faults.md, "Signatures"): FM4, NA4 and the sidebands at
GMF ± k f_driving of the driving gear for a growing crack, a widening and a lengthening spall and
a growing breakage on driving tooth 5 and a growing eccentricity of the driving gear, with
perfect teeth and with ISO class 5 teeth, through the housing accelerometer synchronised on the
tachometer (``monitor``'s defaults).
test/test_revolution.py checks the series with :func:`series`.

    .venv/bin/python scripts/fault_series_figure.py [IMAGES_DIR]

It also draws docs/images/crack_series_chain.png (docs/sensor.md, "Diagnosability through the
chain"): the crack series from the ideal signal (the noise-free y1 acceleration on the true
shaft angle) beside the housing accelerometer on the tachometer.
"""

from __future__ import annotations

import functools
import sys
from pathlib import Path

import numpy as np

from gear_vibration_sim import params, plots
from gear_vibration_sim.cli.monitor import Run, gear_angle
from gear_vibration_sim.integrate import CHANNELS, Stepper
from gear_vibration_sim.monitoring.blocks import Block, monitor_signal
from gear_vibration_sim.monitoring.tsa import points_per_revolution, samples_per_revolution

OPERATING_POINT = {"speed_rpm": 1500.0, "load_torque_nm": 100.0}
"""Table 1 sun-planet at 1500 rpm and 100 N*m (the issue's operating point)."""

HUNTING_REVOLUTIONS = 31
"""Revolutions of the 19-tooth sun per hunting period (589 / 19): a TSA over them cancels every
order of the 31-tooth planet's per-tooth content exactly (the comb filter's zeros), so the
driving gear's TSA keeps only its own teeth."""


SEVERITY: dict[str, tuple[tuple[str, dict], ...]] = {
    "crack": tuple((f"{q * 1e3:g} mm", {"crack_depth_m": q, "crack_tooth": 5})
                   for q in (0.5e-3, 1e-3, 2e-3)),
    "spall": tuple((f"{w:g} of the face", {"spall_tooth": 5, "spall_length_m": 2e-3,
                                           "spall_width_ratio": w})
                   for w in (0.25, 0.5, 0.75)),
    "spall_length": tuple((f"{q * 1e3:g} mm long", {"spall_tooth": 5, "spall_length_m": q,
                                                    "spall_width_ratio": 0.5})
                          for q in (0.5e-3, 1e-3, 2e-3)),
    "breakage": tuple((f"{r:g} of the addendum", {"breakage_tooth": 5, "breakage_ratio": r})
                      for r in (0.1, 0.25, 0.5)),
    "eccentricity": tuple((f"{e * 1e6:g} um", {"eccentricity_driving_m": e})
                          for e in (10e-6, 20e-6, 40e-6)),
}
"""Each fault on driving tooth 5, growing: crack depth, spall width (2 mm long at the pitch
point), spall length (over half the face: the crack's 0.5, 1, 2 mm), share of the addendum
broken off; and the driving gear's eccentricity."""


@functools.cache
def block(grade: int, fault: tuple = (), ideal: bool = False,
          load_torque_nm: float = OPERATING_POINT["load_torque_nm"]) -> Block:
    """The driving gear's one TSA block as ``monitor`` sees it: the housing accelerometer
    (housing modes, anti-alias filter, noise), synchronised on the tachometer ``tacho_driving``
    (``cli.monitor.gear_angle``: smoothed pulse times), one TSA over the hunting period after 3
    revolutions; ``ideal``: the noise-free y1 acceleration on the true angle instead.
    ``fault``: the fault parameters as (name, value) pairs; every run starts from the healthy
    gear's state (``Stepper.update``). ``load_torque_nm``: the load, 100 N·m (the issue's) by
    default.
    """
    base = params.updated(params.defaults(), {**OPERATING_POINT, "accuracy_grade": grade,
                                              "load_torque_nm": load_torque_nm})
    channel, source = (("y1_acceleration_m_s2", "driving_angle_rad") if ideal
                       else ("housing_acceleration_m_s2", "tacho_driving"))
    fs = base["sample_rate_hz"]
    stepper = Stepper(base)
    stepper.update(params.updated(base, dict(fault)))
    run = Run(None, list(CHANNELS), stepper.advance(int(1.5 * fs))[int(0.12 * fs):], base)
    return _monitor(run, channel, source, base["tacho_jitter_s"])[0]


def _monitor(run: Run, channel: str, source: str, jitter_s: float,
             settle_s: float = 0.0) -> list[Block]:
    """The driving gear's hunting-period blocks of ``channel`` of ``run``, synchronised on
    ``source`` (a tachometer channel of pulse jitter ``jitter_s``, or the true angle;
    ``cli.monitor.gear_angle``), the first at the first whole revolution from ``settle_s`` (s).
    """
    angle, _, _ = gear_angle(run, source, jitter_s)
    points = points_per_revolution(samples_per_revolution(angle))
    return monitor_signal(run.column("time_s"), run.column(channel), angle, 19,
                          HUNTING_REVOLUTIONS, points, settle_s=settle_s)


def signature(grade: int, fault: tuple = (), ideal: bool = False,
              load_torque_nm: float = OPERATING_POINT["load_torque_nm"]
              ) -> tuple[float, float, float]:
    """(FM4, NA4, sidebands) of the driving gear's :func:`block` (the same arguments).
    Sidebands: ``sideband_amplitude``, the sum of the amplitudes (m/s²) of orders Z ± k,
    k = 1, 2, 3 (``monitoring.indicators.SIDEBAND_ORDERS``).
    """
    found = block(grade, fault, ideal, load_torque_nm).indicators
    return found.fm4, found.na4, found.sideband_amplitude


def kurtosis_terms(grade: int, fault: tuple) -> dict[str, float]:
    """The terms by which a fault moves the kurtosis (FM4) of the driving gear's difference signal.

    b is the healthy gear's difference signal, s what the fault adds to it (both centred;
    ``fault`` as for :func:`block`, its ``accuracy_seed``, if any, applied to both). With
    m_k = E[b^k] the kurtosis of b + s is

        (m_4 + 4 E[b³s] + 6 E[b²s²] + 4 E[bs³] + E[s⁴]) / (m_2 + 2 E[bs] + E[s²])².

    Returns ``fm4_healthy`` and ``fm4_faulty`` (these two), ``r`` = E[s²]/m_2 and
    ``c`` = E[bs]/m_2 (the fault's size and its correlation with b), the overlap
    ``w`` = E[b²s²]/(m_2 E[s²]) (b's mean square where s falls, over its mean square: the
    first-order estimate, for c = 0 and without the odd terms, raises the kurtosis iff
    w > fm4_healthy / 3), and the numerator's cross terms over m_2²: ``odd`` =
    (4 E[b³s] + 4 E[bs³]) / m_2², ``even`` = 6 E[b²s²] / m_2², ``own`` = E[s⁴] / m_2²
    (docs/faults.md, "Signatures").
    """
    seed = tuple(item for item in fault if item[0] == "accuracy_seed")
    b = block(grade, seed).components.difference
    s = block(grade, fault).components.difference - b
    b, s = b - b.mean(), s - s.mean()
    m2 = float(np.mean(b ** 2))

    def kurt(x: np.ndarray) -> float:
        return float(np.mean(x ** 4) / np.mean(x ** 2) ** 2)

    return {"fm4_healthy": kurt(b), "fm4_faulty": kurt(b + s),
            "r": float(np.mean(s ** 2)) / m2, "c": float(np.mean(b * s)) / m2,
            "w": float(np.mean(b ** 2 * s ** 2) / (m2 * np.mean(s ** 2))),
            "odd": float(4 * np.mean(b ** 3 * s) + 4 * np.mean(b * s ** 3)) / m2 ** 2,
            "even": float(6 * np.mean(b ** 2 * s ** 2)) / m2 ** 2,
            "own": float(np.mean(s ** 4)) / m2 ** 2}


def na4_trend(grade: int, seed: int, fault: str = "crack", blocks: int = 3) -> np.ndarray:
    """(4, ``blocks``): NA4 of the driving gear's blocks in one run whose ``fault`` grows live
    (:data:`SEVERITY`: healthy, then the crack 0.5, 1 and 2 mm deep ...), ``blocks``
    hunting-period blocks each: NA4 as it is meant to be read, against the run's own residual
    variance so far, the healthy blocks first (``monitoring.blocks``). The housing
    accelerometer on the tachometer, as :func:`block`; ISO class ``grade`` teeth of
    ``accuracy_seed`` ``seed``. The blocks lie on the severity steps: the first starts where
    the healthy stretch does (a block across a step mixed two severities).
    """
    base = params.updated(params.defaults(), {**OPERATING_POINT, "accuracy_grade": grade,
                                              "accuracy_seed": seed})
    fs = base["sample_rate_hz"]
    revolution_s = 60.0 / base["speed_rpm"]
    stepper = Stepper(base)
    chunks = [stepper.advance(round((0.12 + 3 * revolution_s) * fs))]
    for changes in [{}] + [c for _, c in SEVERITY[fault]]:
        stepper.update(params.updated(stepper.config, changes))
        chunks.append(stepper.advance(round(blocks * HUNTING_REVOLUTIONS * revolution_s * fs)))
    chunks.append(stepper.advance(round(2 * revolution_s * fs)))   # pulses past the last block
    run = Run(None, list(CHANNELS), np.vstack(chunks)[round(0.12 * fs):], base)
    healthy_s = 0.12 + 3 * revolution_s         # the healthy stretch's start: blocks on its steps
    found = _monitor(run, "housing_acceleration_m_s2", "tacho_driving", base["tacho_jitter_s"],
                     settle_s=healthy_s - 0.25 * revolution_s)
    assert abs(found[0].start_s - healthy_s) < 0.01 * revolution_s, found[0].start_s
    return np.array([b.indicators.na4 for b in found[:4 * blocks]]).reshape(4, blocks)


MATE = (("accuracy_gear", "driven"),)
"""The accuracy grade on the healthy driven gear alone (the faulty driving gear's teeth
perfect)."""

DRIVE = (("drive_stiffness_nm_per_rad", 2e4),)
"""Both shafts held through couplings of 20 kN*m/rad (docs/model.md section 5)."""

ROWS = ((0, (), "perfect teeth"), (5, MATE, "class 5 driven gear"),
        (5, (), "class 5 teeth, both gears"))
"""The figure's rows: (grade, setting, label)."""


def series(grade: int, fault: str, setting: tuple = ()) -> np.ndarray:
    """(4, 3): :func:`signature` of the healthy gear, then of the fault at growing severity;
    ``setting``: (name, value) pairs of both, e.g. :data:`MATE` or :data:`DRIVE`.
    """
    return np.array([signature(grade, setting)]
                    + [signature(grade, setting + tuple(changes.items()))
                       for _, changes in SEVERITY[fault]])


def draw_series(out: Path) -> None:
    """Draw every series into ``out`` (PNG) and print them: each row of :data:`ROWS` with
    every fault of :data:`SEVERITY` and the eccentricity with the :data:`DRIVE` train.
    """
    fig = plots.new_figure((12.0, 9.0))
    axes = fig.subplots(len(ROWS), 3, sharex=True)
    names = {"spall": "spall width", "spall_length": "spall length"}
    lines = [(fault, names.get(fault, fault), ()) for fault in SEVERITY] + [
        ("eccentricity", "eccentricity, drive train", DRIVE)]
    for row, (grade, setting, label) in enumerate(ROWS):
        for fault, name, extra in lines:
            found = series(grade, fault, setting + extra)
            print(label, name, np.round(found, 5).tolist())
            for column, ax in enumerate(axes[row]):
                ax.plot(range(4), found[:, column], "o-", label=name)
        for ax, name in zip(axes[row], ("FM4", "NA4", "GMF ± k f_driving, k ≤ 3 (m/s²)"),
                            strict=True):
            ax.set_ylabel(f"{name}\n{label}", fontsize="small")
            ax.grid(True, lw=0.3)
        axes[row, 2].set_yscale("log")
    for ax in axes[-1]:
        ax.set_xticks(range(4), ["healthy", "1", "2", "3"])
    fig.supxlabel("severity step: crack 0.5, 1, 2 mm; spall 25, 50, 75 % of the face (2 mm "
                  "long) and 0.5, 1, 2 mm long (half the face);\nbroken 10, 25, 50 % of the "
                  "addendum; eccentricity 10, 20, 40 um (free gears, and with a drive train of "
                  "20 kN*m/rad)", fontsize="small")
    axes[0, 0].legend(fontsize="small")
    fig.suptitle("Driving tooth 5, 1500 rpm, 100 N*m: housing accelerometer on the "
                 "tachometer, TSA over 31 revolutions")
    plots.save(fig, out)


def draw_crack_ideal_and_chain(out: Path) -> None:
    """Draw the crack series' FM4 and NA4 (perfect teeth) from the ideal signal beside the
    housing accelerometer on the tachometer into ``out`` (PNG; docs/sensor.md,
    "Diagnosability through the chain") and print them.
    """
    fig = plots.new_figure((9.0, 3.8))
    axes = fig.subplots(1, 2)
    depths_mm = [0.0] + [changes["crack_depth_m"] * 1e3 for _, changes in SEVERITY["crack"]]
    for ideal, label in ((True, "ideal: y1 acceleration, true angle"),
                         (False, "sensor chain: housing accelerometer, tachometer")):
        found = np.array([signature(0, (), ideal)] + [
            signature(0, tuple(changes.items()), ideal) for _, changes in SEVERITY["crack"]])
        print(label, np.round(found[:, :2], 4).tolist())
        for ax, column, name in zip(axes, (0, 1), ("FM4", "NA4"), strict=True):
            healthy = found[0, column]
            ax.plot(depths_mm, 100 * (found[:, column] / healthy - 1), "o-",
                    label=f"{label} (healthy {healthy:.2f})")
            ax.set_xlabel("crack depth (mm), driving tooth 5")
            ax.set_ylabel(f"{name} change from healthy (%)")
            ax.grid(True, lw=0.3)
    axes[1].legend(fontsize="small", loc="upper left")
    fig.suptitle("Crack series, 1500 rpm, 100 N*m, perfect teeth (TSA over 31 revolutions)")
    plots.save(fig, out)


if __name__ == "__main__":
    images = (Path(sys.argv[1]) if len(sys.argv) > 1
              else Path(__file__).parents[1] / "docs" / "images")
    draw_series(images / "fault_series.png")
    draw_crack_ideal_and_chain(images / "crack_series_chain.png")
