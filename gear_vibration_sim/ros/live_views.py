"""What the stream shows besides the raw samples, without ROS: the channels of the lean
``vibration`` topic, the amplitude spectrum of the last second, and the condition indicators
of the driving gear block by block.

- :func:`view_channels`: the ``vibration`` topic's channels, chosen by name from the waveform's:
  the vibration channel (the first of :data:`VIBRATION_CHANNELS` present) first, then the
  shaft-angle and tachometer channels present (:data:`ANGLE_CHANNELS`), then ``time_s``.
- :class:`RecentSamples`: a ring buffer of the last second of one channel; its
  :meth:`~RecentSamples.spectrum` is :func:`gear_vibration_sim.analysis.signals.amplitude_spectrum`
  (periodic Hann, amplitude-correct) of that second, so bin k is at k × fs / round(fs) ≈ k Hz.
- :func:`driving_gear_monitor`: a :class:`~gear_vibration_sim.monitoring.BlockMonitor` on the
  driving gear (its teeth, ``monitor_revolutions`` per block, the first block after the run's
  start-up transient, ``integrate.settling_time_s``), or None when off or when the
  waveform has no ``driving_angle_rad``; its blocks are laid out as
  ``monitoring.FIELDS`` (``Block.values``: the columns of ``gear-vibration-sim monitor``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from gear_vibration_sim.analysis.signals import Spectrum, amplitude_spectrum
from gear_vibration_sim.geometry import GearPair
from gear_vibration_sim.integrate import VIBRATION_CHANNELS, settling_time_s, vibration_channel
from gear_vibration_sim.model import System
from gear_vibration_sim.monitoring import BlockMonitor
from gear_vibration_sim.monitoring.tsa import points_per_revolution
from gear_vibration_sim.profiles import Profile, speed_profile

ANGLE_CHANNELS = ("driving_angle_rad", "driven_angle_rad", "tacho_driving", "tacho_driven")
"""Shaft-angle and tachometer channels ``vibration`` carries when the waveform has them."""

MONITOR_ANGLE = "driving_angle_rad"
"""The channel the live monitor resamples on (the driving gear's angle, wrapped to [0, 2π))."""

def view_channels(channels: Sequence[str]) -> tuple[str, ...]:
    """The ``vibration`` topic's channels (module docstring): vibration first, so a plot of
    ``data[0:n-1]`` is the vibration channel whatever channels follow.
    """
    return (vibration_channel(channels), *(c for c in ANGLE_CHANNELS if c in channels),
            "time_s")


class RecentSamples:
    """The last ``size`` samples of one channel, oldest first (a ring buffer: each
    :meth:`push` writes at most two slices, no per-sample loop).
    """

    def __init__(self, size: int) -> None:
        if size < 4:
            raise ValueError(f"a window of {size} samples (at least 4)")
        self._ring = np.zeros(int(size))
        self._next = 0       # where the next sample goes
        self.count = 0       # samples pushed so far

    @property
    def full(self) -> bool:
        """True once ``size`` samples have been pushed."""
        return self.count >= self._ring.size

    def push(self, x: np.ndarray) -> None:
        """Append samples (1-D), dropping the oldest beyond ``size``."""
        x = np.asarray(x, dtype=float).ravel()
        self.count += x.size
        x = x[-self._ring.size:]
        n, size = x.size, self._ring.size
        first = min(n, size - self._next)
        self._ring[self._next:self._next + first] = x[:first]
        self._ring[:n - first] = x[first:]
        self._next = (self._next + n) % size

    def values(self) -> np.ndarray:
        """The held samples, oldest first (a copy)."""
        if not self.full:
            return self._ring[:self.count].copy()
        return np.concatenate((self._ring[self._next:], self._ring[:self._next]))

    def spectrum(self, sample_rate_hz: float) -> Spectrum:
        """Amplitude spectrum of the held samples (mean removed; Hann, amplitude-correct)."""
        return amplitude_spectrum(self.values(), 1.0 / sample_rate_hz, detrend=True)


def driving_gear_monitor(cfg: Mapping[str, Any], channels: Sequence[str],
                         system: System | None = None, speed: Profile | None = None,
                         turned_rad: float | None = None) -> BlockMonitor | None:
    """A block monitor of the driving gear for ``cfg`` (``monitor_revolutions`` per block), or
    None when ``monitor_revolutions`` is 0 or ``channels`` lack :data:`MONITOR_ANGLE`.

    Its first block starts after ``integrate.settling_time_s`` of ``cfg`` (``system``: the
    running stepper's model, else built) for the vibration channel of ``channels``: the
    start-up transient of a run from rest stays out of NA4's running variance.

    Angle points per revolution: :func:`monitor_points` of ``cfg`` and ``speed`` (the running
    speed profile, else that of ``cfg``). ``turned_rad``: the driving gear's unwrapped angle
    at the last sample before the monitor's first (a monitor started within a run counts the
    revolutions from the run's start; None: from its first sample).
    """
    if cfg["monitor_revolutions"] == 0 or MONITOR_ANGLE not in channels:
        return None
    return BlockMonitor(GearPair.from_config(cfg).teeth_1,
                        monitor_points(cfg, speed_profile(cfg) if speed is None else speed),
                        cfg["monitor_revolutions"],
                        settle_s=monitor_settling_s(cfg, channels, system),
                        turned_rad=turned_rad)


def monitor_settling_s(cfg: Mapping[str, Any], channels: Sequence[str],
                       system: System | None = None) -> float:
    """How long (s) the monitor's blocks wait after the run's start, or after a live change of
    the operating conditions (speed, load, their profiles): ``integrate.settling_time_s`` of
    ``cfg`` for the vibration channel of ``channels``.
    """
    return settling_time_s(cfg, system,
                           housing=vibration_channel(channels) == VIBRATION_CHANNELS[0])


def monitor_points(cfg: Mapping[str, Any], speed: Profile) -> int:
    """Angle points per revolution of the driving gear's monitor for ``cfg`` and its speed
    profile ``speed`` (the running one: a file profile is not read again):
    :func:`~gear_vibration_sim.monitoring.tsa.points_per_revolution` of the samples per
    revolution at ``sample_rate_hz`` and the profile's slowest speed (``Profile.lowest``: for
    a constant profile ``speed_rpm``), the rule of ``monitor``, which takes the slowest
    revolution of a recording: a grid for a faster speed folds the orders above its Nyquist
    order when the gear slows. A sample rate below twice the mesh frequency gives indicators of
    an interpolated signal, never a refused configuration.
    """
    return points_per_revolution(cfg["sample_rate_hz"] * 60.0 / speed.lowest,
                                 GearPair.from_config(cfg).teeth_1)
