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

import math
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

import numpy as np

from gear_vibration_sim.profiles import PROFILE_NAMES, Profile, load_profile, speed_profile

STEP_SHARE = 0.01
"""Smallest change of a ``ramp`` or ``file`` segment, as a share of the profile's largest
value, that :func:`profile_steps` takes for a step: a noisy file's wiggles (0.2 N·m on
100 N·m) can be fast and, by chance, one-way over a settling time; the load steps whose
transient spoiled NA4's ensemble were tens of percent."""


def profile_steps(profile: Profile, t0_s: float, t1_s: float, within_s: float = 0.0
                  ) -> list[float]:
    """Times (s) in (``t0_s``, ``t1_s``) at which ``profile`` steps: the knots of a ``steps``
    profile where its value changes, and both ends of a ``ramp`` or ``file`` segment fast
    enough that its change, spread over ``within_s`` (s), matches what the profile moves in
    all (its total variation) from ``within_s`` before the segment to ``within_s`` after it,
    and the profile moves on the whole one way there, mostly by that segment (its net change
    at least half that variation, and at most twice the segment's; the change at least
    :data:`STEP_SHARE` of the profile's largest value): a change faster than the
    system settles excites it as a step does, whereas a
    file sampled finely along a slow curve has short segments that each change little of
    what their neighbours move, and a noisy file's wiggles, each as fast, go back and forth.
    A sine is no step. Array work, no loop over the knots.
    """
    if profile.kind in ("constant", "sine"):
        return []
    times = profile.start_s + np.asarray(profile.times, dtype=float)
    change = np.abs(np.diff(np.asarray(profile.values, dtype=float)))
    a, b = times[:-1], times[1:]
    if profile.kind == "steps":
        steps = b[change > 0]
    else:
        # the variation within the window exactly: the cumulative variation of a
        # piecewise-linear curve is piecewise linear too (whole segments reaching into the
        # window overstated it: a slow ramp after a 30 ms jump hid the jump, outside review)
        moved = np.concatenate(([0.0], np.cumsum(change)))
        variation = (np.interp(b + within_s, times, moved)
                     - np.interp(a - within_s, times, moved))
        net = np.abs(profile.value(b + within_s) - profile.value(a - within_s))
        fast = ((change >= STEP_SHARE * float(np.max(np.abs(profile.values))))
                & (change * within_s >= variation * (b - a))
                & (2 * net >= variation) & (2 * change >= net))
        steps = np.concatenate((a[fast], b[fast]))
    return sorted({float(t) for t in steps if t0_s < t < t1_s})


def _stretches(cfg: Mapping[str, Any], changes: Sequence[tuple[float, Mapping[str, Any]]],
               t1_s: float, start_s: float = 0.0
               ) -> Iterator[tuple[float, float, Profile, Profile]]:
    """(start, end, speed profile, load profile) (s, and the profiles in force) of each stretch
    of a run of configuration ``cfg``, its profiles started at ``start_s``, with the live
    ``changes`` (simulated time, the values set), in time order, up to ``t1_s``: a change of a
    :data:`profiles.PROFILE_NAMES` parameter restarts both profiles at its time, as
    ``integrate.Stepper.apply`` does.
    """
    current, start = dict(cfg), float(start_s)
    for time_s, values in [*changes, (t1_s, {})]:
        restarts = any(current.get(n) != v for n, v in values.items() if n in PROFILE_NAMES)
        if restarts or time_s >= t1_s:
            speed, load = (make(current).starting_at(start) for make in (speed_profile,
                                                                           load_profile))
            yield start, min(time_s, t1_s), speed, load
            start = time_s
        current.update(values)
        if time_s >= t1_s:
            return


def condition_steps(cfg: Mapping[str, Any], changes: Sequence[tuple[float, Mapping[str, Any]]],
                    t0_s: float, t1_s: float, within_s: float = 0.0, start_s: float = 0.0
                    ) -> list[float]:
    """Times (s, increasing) in (``t0_s``, ``t1_s``) at which the speed or the load steps in a
    run of configuration ``cfg`` (its profiles starting at ``start_s``: 0, the run's start, or
    a file's ``recordings.layout.PROFILES_START_KEY``) and the live ``changes`` (simulated
    time, the values set), in time order: every change of a ``profiles.PROFILE_NAMES``
    parameter and the steps of the profiles in force (:func:`profile_steps`, ``within_s``).
    """
    steps: list[float] = []
    for start, end, speed, load in _stretches(cfg, changes, t1_s, start_s):
        if t0_s < start < t1_s:
            steps.append(start)
        steps += profile_steps(speed, max(t0_s, start), end, within_s)
        steps += profile_steps(load, max(t0_s, start), end, within_s)
    return sorted(set(steps))


def condition_values(cfg: Mapping[str, Any], changes: Sequence[tuple[float, Mapping[str, Any]]],
                     time_s: np.ndarray, start_s: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(speed in rpm, load in N·m) at each sample of ``time_s`` (s, increasing) of a run of
    configuration ``cfg`` (its profiles started at ``start_s``) with the live ``changes``, as
    ``integrate.Stepper`` applies them and its operating channels
    (``integrate.OPERATING_CHANNELS``) record them: the mean of the profile in force over
    each sample's interval (to the next sample; the last one's as long
    as the one before), a change acting from the first sample at or after it. A recorded
    channel that departs from these is a run that ``cfg`` and ``changes`` do not describe.
    """
    time_s = np.asarray(time_s, dtype=float)
    step = time_s[-1] - time_s[-2] if time_s.size > 1 else 1.0
    edges = np.append(time_s, time_s[-1] + step)
    out = np.empty((2, time_s.size))
    for start, end, *profiles in _stretches(cfg, changes, math.inf, start_s):
        lo, hi = np.searchsorted(time_s, [start, end])
        if hi > lo:
            span = edges[lo:hi + 1]
            for row, profile in enumerate(profiles):
                out[row, lo:hi] = (profile.base if profile.kind == "constant"   # as the stepper
                                   else np.diff(profile.integral(span)) / np.diff(span))
    return out[0], out[1]
