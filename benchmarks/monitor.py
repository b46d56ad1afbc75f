"""Speed of ``gear-vibration-sim monitor`` on a 60 s recording (faults issue: target <= 5 s).

A synthetic 60 s run at 25.6 kHz (the node's default rate): every waveform channel the node
publishes (filled with noise) plus the shaft angles ``driving_angle_rad`` and ``driven_angle_rad``
and their tachometers ``tacho_driving``, ``tacho_driven`` (1 for ``tacho_pulse_width_s`` from each
revolution's start, else 0) and the mesh phase (z1 cycles per driving turn), the acceleration
channels (y1 and the housing accelerometer, ``monitor``'s default) a gear signal with a tooth fault
(``monitoring.synthetic``); ``monitor`` synchronises on ``tacho_driving`` as it does by default.
The run is written as the recorder writes MCAP (one waveform message per 50 Hz tick) and as
``simulate`` writes NPZ and CSV, and ``monitor --gear driving --revolutions 10`` is timed on each,
in this process (CLI imports done before timing). The driving gear turns at 1500 rpm: 1500
revolutions, the last ending after the last sample, so 149 blocks. Then the incremental API: the
same samples fed to ``BlockMonitor`` in 512-sample chunks, as a node would; its figure is the
real-time factor (signal seconds per second of processing).

    .venv/bin/python benchmarks/monitor.py

Everything runs in this process (no child process to leave behind); the files are in a
temporary directory removed at exit.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from gear_vibration_sim import params
from gear_vibration_sim.cli import main as cli
from gear_vibration_sim.integrate import CHANNELS
from gear_vibration_sim.monitoring import BlockMonitor
from gear_vibration_sim.monitoring.synthetic import gear_signal
from gear_vibration_sim.monitoring.tsa import points_per_revolution

DURATION_S, FS, TICK_SAMPLES = 60.0, 25600.0, 512
TARGET_S = 5.0


def synthetic_run() -> tuple[list[str], np.ndarray, dict]:
    cfg = params.defaults()
    n = int(DURATION_S * FS)
    t = np.arange(n) / FS
    theta1 = 2 * math.pi * cfg["speed_rpm"] / 60 * t
    theta2 = theta1 * cfg["teeth_sun"] / cfg["teeth_planet"]
    channels = list(CHANNELS)
    rows = np.random.default_rng(0).normal(size=(n, len(channels)))
    rows[:, 0] = t
    for name in ("speed_rpm", "load_torque_nm"):     # the operating point the run is made at
        rows[:, channels.index(name)] = cfg[name]
    signal = gear_signal(theta1, cfg["teeth_sun"], (1.0, 0.4), fault_tooth=4,
                         fault_amplitude=0.3, noise_std=0.1)
    for name in ("y1_acceleration_m_s2", "housing_acceleration_m_s2"):
        rows[:, channels.index(name)] = signal
    for gear, theta in (("driving", theta1), ("driven", theta2)):
        rows[:, channels.index(f"{gear}_angle_rad")] = np.mod(theta, 2 * math.pi)
        width_rad = 2 * math.pi * cfg["speed_rpm"] / 60 * cfg["tacho_pulse_width_s"]
        rows[:, channels.index(f"tacho_{gear}")] = np.mod(theta, 2 * math.pi) < width_rad
    # the mesh phase z1 cycles per driving turn, as the model's (monitor checks the run's
    # teeth by it: a channel of noise there was refused)
    rows[:, channels.index("mesh_phase")] = np.mod(cfg["teeth_sun"] * theta1 / (2 * math.pi), 1.0)
    return channels, rows, cfg


def write_files(folder: Path, channels, rows, cfg) -> dict[str, Path]:
    from gear_vibration_sim.ros import messages
    from gear_vibration_sim.ros.recorder import McapRecorder

    paths = {fmt: folder / f"run.{fmt}" for fmt in ("mcap", "npz", "csv")}
    with McapRecorder(folder, "gear_vibration", cfg, path=paths["mcap"]) as rec:
        for start in range(0, len(rows), TICK_SAMPLES):
            block = rows[start:start + TICK_SAMPLES]
            rec.write("/waveform", messages.waveform(block, channels), int(block[0, 0] * 1e9))
    np.savez(paths["npz"], data=rows, channels=np.array(channels),
             config=np.array(json.dumps(cfg)))
    with open(paths["csv"], "w", encoding="utf-8") as f:
        f.write(",".join(channels) + "\n")
        np.savetxt(f, rows, delimiter=",", fmt="%.10g")
    return paths


def timed_monitor(path: Path, out: Path) -> float:
    t0 = time.perf_counter()
    status = cli(["monitor", str(path), "--gear", "driving", "--revolutions", "10",
                   "--out", str(out)])
    elapsed = time.perf_counter() - t0
    if status != 0:
        raise SystemExit(f"monitor failed on {path} (status {status})")
    return elapsed


def incremental_rate(channels, rows, cfg) -> tuple[float, int]:
    """Real-time factor of BlockMonitor fed tick by tick, and the blocks it returned."""
    t, x, angle = (rows[:, channels.index(c)] for c in
                   ("time_s", "y1_acceleration_m_s2", "driving_angle_rad"))
    points = points_per_revolution(FS / (cfg["speed_rpm"] / 60))
    monitor = BlockMonitor(cfg["teeth_sun"], points, 10)
    blocks = 0
    t0 = time.perf_counter()
    for start in range(0, len(t), TICK_SAMPLES):
        end = start + TICK_SAMPLES
        blocks += len(monitor.feed(t[start:end], x[start:end], angle[start:end]))
    return DURATION_S / (time.perf_counter() - t0), blocks


def main() -> None:
    print(f"cpu count: {os.cpu_count()}, load average before: {os.getloadavg()[0]:.2f}")
    import gear_vibration_sim.recordings.reading  # noqa: F401  (import time is not the figure)
    channels, rows, cfg = synthetic_run()
    with tempfile.TemporaryDirectory(prefix="bench_monitor_") as tmp:
        folder = Path(tmp)
        t0 = time.perf_counter()
        paths = write_files(folder, channels, rows, cfg)
        print(f"wrote the 60 s run ({rows.shape[0]} samples x {rows.shape[1]} channels) as "
              f"MCAP, NPZ, CSV in {time.perf_counter() - t0:.1f} s")
        seconds = {fmt: timed_monitor(path, folder / f"{fmt}.csv")
                   for fmt, path in paths.items()}
        blocks = len((folder / "mcap.csv").read_text().splitlines()) - 1
    rate, fed_blocks = incremental_rate(channels, rows, cfg)
    for fmt, s in seconds.items():
        print(f"monitor on the 60 s {fmt.upper()} run ({blocks} blocks): {s:.2f} s; "
              f"target <= {TARGET_S:g} s: ratio {s / TARGET_S:.2f}")
    print(f"BlockMonitor fed {TICK_SAMPLES}-sample ticks: {rate:.0f}x real time "
          f"({fed_blocks} blocks)")
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    print(f"monitor_mcap_s={seconds['mcap']:.2f} monitor_npz_s={seconds['npz']:.2f} "
          f"monitor_csv_s={seconds['csv']:.2f} target_s={TARGET_S:g} "
          f"incremental_realtime_factor={rate:.0f}")


if __name__ == "__main__":
    main()
