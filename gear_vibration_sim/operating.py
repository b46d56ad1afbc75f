"""Where a run's operating conditions step: its speed and load, as configured and changed live.

A condition-monitoring pipeline compares blocks at one operating condition: NA4 normalises by
the mean residual variance of its run ensemble (Zakrajsek, NASA TM-105950, 1993), which a
block over a load step (a healthy gear's NA4 108 in the block, 1e-11 in every later one)
ruins, and a drive's own speed and torque signals gate its acquisitions. A run of the package
records them: its configuration (the speed and load profiles, docs/profiles.md) and, in an
MCAP recording, every live parameter change at the simulated time it applied
(``recordings.reading.read_parameter_changes``). :func:`condition_steps` replays them as
``integrate.Stepper`` applies them: a change of ``speed_rpm``, ``load_torque_nm`` or a
profile parameter restarts both profiles at its time (``profiles.Profile.starting_at``), so
the quantities may jump there; between changes a ``steps`` profile jumps at its knots, and a
``ramp`` or ``file`` segment that changes the value faster than the system settles acts as a
step.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from gear_vibration_sim.profiles import PROFILE_NAMES, Profile, load_profile, speed_profile

STEP_SHARE = 0.01
"""Smallest change of a ``ramp`` or ``file`` segment, as a share of the profile's largest
value, that :func:`profile_steps` takes for a step: a noisy file's wiggles (0.2 N·m on
100 N·m) can be fast and, by chance, one-way over a settling time; the load steps whose
transient spoiled NA4's ensemble were tens of percent."""


def fast_changes(times_s: np.ndarray, values: np.ndarray, within_s: float,
                 scale: float) -> tuple[np.ndarray, np.ndarray]:
    """(starts, ends) (s) of the stretches over which the piecewise-linear curve through
    (``times_s``, ``values``) steps: moves one way faster than the system settles.

    A segment is fast when its rate, over ``within_s`` (s), covers what the curve moves in all
    (its total variation) from ``within_s`` before the segment to ``within_s`` after it, and
    the curve moves on the whole one way there (its net change at least half that variation);
    consecutive fast segments of one sign make a stretch, a step when it carries at least half
    the net change around it and :data:`STEP_SHARE` of ``scale``. A change faster than the
    system settles excites it as a step does. The rule holds however finely the curve is
    sampled (a segment's test is its rate, a stretch's its change), so a profile's knots
    (:func:`profile_steps`) and a recorded channel's samples (:func:`channel_steps`) give the
    same steps, to a sample: a file sampled finely along a slow curve has no fast segment,
    and a noisy file's wiggles, each as fast, go back and forth. A sine is no step. Array
    work, no loop over the samples.
    """
    times, values = np.asarray(times_s, dtype=float), np.asarray(values, dtype=float)
    change = np.diff(values)
    if change.size == 0:
        return np.empty(0), np.empty(0)
    a, b = times[:-1], times[1:]
    moved = np.concatenate(([0.0], np.cumsum(np.abs(change))))

    def around(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(total variation, |net change|) from ``within_s`` before ``lo`` to after ``hi``."""
        first = np.maximum(np.searchsorted(times, lo - within_s, "right") - 1, 0)
        last = np.minimum(np.searchsorted(times, hi + within_s), change.size)
        net = np.interp(hi + within_s, times, values) - np.interp(lo - within_s, times, values)
        return moved[last] - moved[first], np.abs(net)

    variation, net = around(a, b)
    sign = np.sign(change) * ((np.abs(change) * within_s >= variation * (b - a))
                              & (2 * net >= variation) & (change != 0))
    # stretches: runs of one nonzero sign
    edges = np.flatnonzero(np.diff(np.concatenate(([0.0], sign, [0.0]))))
    first, last = edges[:-1], edges[1:]            # segments first .. last - 1 of each run
    keep = sign[first] != 0
    first, last = first[keep], last[keep]
    moved_by = np.abs(values[last] - values[first])
    _, net = around(times[first], times[last])
    step = (moved_by >= STEP_SHARE * scale) & (2 * moved_by >= net)
    return times[first[step]], times[last[step]]


def profile_steps(profile: Profile, t0_s: float, t1_s: float, within_s: float = 0.0
                  ) -> list[float]:
    """Times (s) in (``t0_s``, ``t1_s``) at which ``profile`` steps: the knots of a ``steps``
    profile where its value changes, and the :func:`fast_changes` of a ``ramp`` or ``file``
    profile's knots (``within_s``: the settling time; :data:`STEP_SHARE` of the profile's
    largest value). A constant or a sine profile has none.
    """
    if profile.kind in ("constant", "sine"):
        return []
    times = profile.start_s + np.asarray(profile.times, dtype=float)
    values = np.asarray(profile.values, dtype=float)
    if profile.kind == "steps":
        steps = times[1:][np.diff(values) != 0]
    else:
        steps = np.concatenate(fast_changes(times, values, within_s,
                                            float(np.max(np.abs(values)))))
    return sorted({float(t) for t in steps if t0_s < t < t1_s})


def channel_steps(time_s: np.ndarray, values: np.ndarray, within_s: float) -> list[float]:
    """Times (s) strictly within a recorded operating channel (``integrate.OPERATING_CHANNELS``:
    each sample the profile's mean over its interval, so a ``steps`` knot shows as a jump over
    one or two samples) at which it steps: its :func:`fast_changes` (``within_s``: the
    settling time; :data:`STEP_SHARE` of its largest value): both ends of a stretch, one time
    for a jump (a stretch of at most two sample intervals: the first sample holding the new
    value, where a ``steps`` knot or a live change that made it is found from the
    configuration, :func:`condition_steps`).
    """
    time_s, values = np.asarray(time_s, dtype=float), np.asarray(values, dtype=float)
    if values.size < 2 or np.ptp(values) == 0.0:
        return []
    starts, ends = fast_changes(time_s, values, within_s, float(np.max(np.abs(values))))
    jump = ends - starts <= 2.5 * float(np.median(np.diff(time_s)))
    steps = np.concatenate((ends, starts[~jump]))
    return sorted({float(t) for t in steps if time_s[0] < t < time_s[-1]})


def condition_steps(cfg: Mapping[str, Any], changes: Sequence[tuple[float, Mapping[str, Any]]],
                    t0_s: float, t1_s: float, within_s: float = 0.0) -> list[float]:
    """Times (s, increasing) in (``t0_s``, ``t1_s``) at which the speed or the load steps in a
    run of configuration ``cfg`` at time 0 (its profiles starting then) and the live
    ``changes`` (simulated time, the values set), in time order: every change of a
    ``profiles.PROFILE_NAMES`` parameter and the steps of the profiles in force
    (:func:`profile_steps`, ``within_s``).
    """
    steps: list[float] = []
    current, start = dict(cfg), 0.0
    for time_s, values in [*changes, (t1_s, {})]:
        speed, load = (make(current).starting_at(start) for make in (speed_profile,
                                                                       load_profile))
        end = min(time_s, t1_s)
        steps += profile_steps(speed, max(t0_s, start), end, within_s)
        steps += profile_steps(load, max(t0_s, start), end, within_s)
        if any(current.get(n) != v for n, v in values.items() if n in PROFILE_NAMES):
            if t0_s < time_s < t1_s:
                steps.append(time_s)
            start = time_s
        current.update(values)
    return sorted(set(steps))
