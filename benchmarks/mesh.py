"""Speed and memory of the full-revolution mesh tables (issue "faults", "Speed and memory").

Measured with every fault active at once (a crack, a spall on the driven gear, a broken tooth,
wear on both gears, both eccentricities, ISO class 6), so the tables span the whole hunting
period: on the default sun-planet pair (19/31: 589 mesh cycles) and on the planet-ring pair
(31/81: 2511 mesh cycles, ``_internal``), at the default ``stiffness_table_points``:

* ``fault_table_ms``: a live fault change, :meth:`mesh.RevolutionMesh.build` and reading every
  table the kernels take from it (``model.build_system`` reads the pair stiffness, the
  deviations, the total stiffness and the friction rows, assembled on access), with the healthy
  pair's parts already computed (as in a running node; each run moves the faulty teeth, so
  nothing of the faults is reused); target 200 ms;
* ``cold_table_ms``: the same with every cache cleared first (a new pair or table size);
* ``revolution_table_mb``: the memory the tables hold (``RevolutionMesh.nbytes``); target
  50 MB;
* ``kernel_table_mb``: what the system built on them holds for the kernels (a running
  stepper's tables; the revolution tables are not kept): N samples of (4 + 2 J) kernel columns
  and 2 output columns (``System.tables``, ``System.output_tables``); target 50 MB on the
  default pair, none on the planet-ring pair;
* ``peak_build_mb``: the peak of the memory numpy allocates while building and reading the
  tables (tracemalloc), tables included;
* ``gil_hold_ms_internal``: the longest the planet-ring pair's live change holds the GIL at a
  stretch (the longest a thread asking for it every millisecond waited beyond its sleep,
  median over the runs): what a node's ticks wait while a change is prepared beside them;
  target one tick at the default ``publish_rate_hz`` (20 ms). Its baseline, measured alike:
  ``np.tile`` of the healthy period into a table of the pair stiffness's size, the copy the
  build made before (``gil_hold_ms_tile_internal``).

Each time is the median of ``--repeat`` runs. Usage: ``python benchmarks/mesh.py``.
Last line: ``fault_table_ms=... cold_table_ms=... revolution_table_mb=... kernel_table_mb=...
peak_build_mb=... fault_table_ms_internal=... revolution_table_mb_internal=...
kernel_table_mb_internal=... gil_hold_ms_internal=... gil_hold_ms_tile_internal=...``.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import threading
import time
import tracemalloc
from collections.abc import Callable

import numpy as np
from report import print_figures  # benchmarks/report.py: the script's folder is on sys.path

from gear_vibration_sim import mesh, model, params, stiffness
from gear_vibration_sim.geometry import GearPair

TARGETS = {"fault_table_ms": 200.0, "cold_table_ms": None,
           "revolution_table_mb": mesh.MEMORY_TARGET_MB,
           "kernel_table_mb": mesh.MEMORY_TARGET_MB,
           "peak_build_mb": None, "fault_table_ms_internal": 200.0,
           "revolution_table_mb_internal": mesh.MEMORY_TARGET_MB,
           "kernel_table_mb_internal": None,
           "gil_hold_ms_internal": 1e3 / params.defaults()["publish_rate_hz"],
           "gil_hold_ms_tile_internal": None}
"""The issue's bounds (None: reported, no target)."""


def every_fault(tooth: int, pair: str = "external") -> dict:
    """Every fault at once, the faulty teeth moved by ``tooth``."""
    return params.updated(params.defaults(), {
        "pair": pair, "crack_depth_m": 2e-3, "crack_tooth": tooth % 19, "spall_gear": "driven",
        "spall_tooth": (tooth + 5) % 31, "spall_length_m": 2e-3, "spall_width_ratio": 0.5,
        "breakage_tooth": (tooth + 7) % 19, "breakage_ratio": 0.5,
        "wear_depth_driving_m": 1e-5, "wear_depth_driven_m": 1e-5,
        "eccentricity_driving_m": 2e-5, "eccentricity_driven_m": 3e-5,
        "accuracy_grade": 6, "accuracy_seed": tooth})


def read(table: mesh.RevolutionMesh) -> int:
    """Read every table the kernels take (``RevolutionMesh.kernel_rows``, as
    ``model.build_system`` does); their bytes.
    """
    rows = table.kernel_rows()
    return sum(getattr(rows, f.name).nbytes for f in dataclasses.fields(rows))


def kernel_bytes(cfg: dict) -> int:
    """Bytes of the kernel and output tables of ``model.build_system(cfg)``."""
    system = model.build_system(cfg)
    return system.tables.nbytes + system.output_tables.nbytes


def clear_caches() -> None:
    """Forget the healthy pair's parts (what a new pair or table size recomputes)."""
    mesh._healthy.cache_clear()
    stiffness._smooth_table.cache_clear()


def median_ms(build, repeat: int, before=None) -> float:
    times = []
    for i in range(repeat):
        if before is not None:
            before()
        t0 = time.perf_counter()
        build(i)
        times.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(times)


def gil_hold_ms(work: Callable[[], object]) -> float:
    """The longest (ms) a thread sleeping 1 ms at a time overslept while ``work`` ran in this
    one: the longest stretch ``work`` held the GIL (a sleep's own jitter, ~0.1 ms, included).
    """
    done = threading.Event()
    worst = 0.0

    def watch() -> None:
        nonlocal worst
        last = time.perf_counter()
        while not done.is_set():
            time.sleep(1e-3)
            now = time.perf_counter()
            worst = max(worst, now - last - 1e-3)
            last = now

    watcher = threading.Thread(target=watch)
    watcher.start()
    try:
        work()
    finally:
        done.set()
        watcher.join()
    return worst * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=11)
    args = parser.parse_args()
    figures: dict[str, float] = {}
    for kind, suffix in (("external", ""), ("internal", "_internal")):
        pair = GearPair.from_config(params.defaults() | {"pair": kind})

        def build(i: int, pair: GearPair = pair, kind: str = kind) -> mesh.RevolutionMesh:
            table = mesh.RevolutionMesh.build(pair, every_fault(i, kind))
            read(table)
            return table

        table = build(0)   # warms the healthy parts
        repeat = args.repeat if not suffix else max(args.repeat // 3, 1)
        figures["fault_table_ms" + suffix] = median_ms(build, repeat)
        if not suffix:
            figures["cold_table_ms"] = median_ms(build, max(args.repeat // 3, 1), clear_caches)
            build(1)
            tracemalloc.start()
            build(2)
            figures["peak_build_mb"] = tracemalloc.get_traced_memory()[1] / 1e6
            tracemalloc.stop()
        if suffix:
            runs = range(1, repeat + 1)
            figures["gil_hold_ms_internal"] = statistics.median(
                gil_hold_ms(lambda i=i: build(i)) for i in runs)
            healthy = table.healthy_pair_stiffness_n_per_m[:, None, :]
            figures["gil_hold_ms_tile_internal"] = statistics.median(
                gil_hold_ms(lambda h=healthy, c=table.cycles: np.tile(h, (1, c, 1)))
                for _ in runs)
        figures["revolution_table_mb" + suffix] = table.nbytes / 1e6
        figures["kernel_table_mb" + suffix] = kernel_bytes(every_fault(0, kind)) / 1e6
        print(f"{kind}: {table.cycles} mesh cycles x {table.points_per_cycle} points, "
              f"{table.healthy_pair_stiffness_n_per_m.shape[0]} slots")
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    print_figures({name: figures[name] for name in TARGETS}, TARGETS, lower_is_better=TARGETS)


if __name__ == "__main__":
    main()
