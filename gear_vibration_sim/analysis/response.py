"""One parameter set's dynamic response after a transient: the data of the paper's four panels.

Time history of the dimensionless relative displacement p, phase portrait (p, p′), amplitude
spectrum and Poincaré section (paper Figs. 15-20, 23-26). The run starts from the static
equilibrium of ``model.build_system`` at mesh phase 0 (as the restarted bifurcation sweep does)
and is integrated by ``integrate.run_batch`` with the step refined as the sweeps refine theirs
(``integrate.Forcing``: at most ``max_step`` in τ). The section is taken once per forcing
period (the tables' period: the mesh period with identical teeth, a revolution or the hunting
period with per-tooth content), over the whole record; the time history, phase portrait and
spectrum hold every step of the record's last forcing periods, as many as
:data:`MAX_HISTORY_STEPS` allow (all of them for identical teeth at the defaults), so that the
589 mesh periods of a hunting period stay affordable. The motion type comes from
:mod:`~gear_vibration_sim.analysis.signals`, the largest Lyapunov exponent (optional) from
``analysis.lyapunov.benettin_batch``. Time is τ = ω_n t, lengths are over b_c.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from gear_vibration_sim.analysis import signals
from gear_vibration_sim.analysis.lyapunov import benettin_batch, benettin_warmup
from gear_vibration_sim.compiled import ahead
from gear_vibration_sim.errors import NumericalError, ParameterError
from gear_vibration_sim.integrate import Forcing, batch_warmup, run_batch
from gear_vibration_sim.model import P_VELOCITY, P, build_system

LYAPUNOV_ALIGN_PERIODS = 20
"""Mesh periods (rounded up to whole forcing periods) that align the tangent vector before the
exponent is averaged."""

MAX_HISTORY_STEPS = 2**21
"""Most RK4 steps the time history keeps (7 states each: 117 MB), but at least one forcing
period."""


@dataclass(frozen=True)
class ResponseSettings:
    """The lengths and the RK4 resolution of a response run: the record counts forcing
    periods (``integrate.Forcing``), the transient and the Lyapunov averaging mesh periods
    T = 2π/Ω rounded up to whole forcing periods.
    """

    transient_periods: int = 300
    """Mesh periods discarded first."""
    record_periods: int = 200
    """Forcing periods recorded: the Poincaré section's points."""
    steps_per_period: int = 128
    """RK4 steps per mesh period; doubled (as often as needed) when the step would exceed
    ``max_step``."""
    lyapunov_periods: int = 0
    """Averaging time of the largest Lyapunov exponent after the record, mesh periods; 0 = not
    computed."""
    max_step: float = 0.1
    """Largest RK4 step in τ (as ``bifurcation.SweepSettings.max_step``)."""

    def check(self) -> None:
        """Raise :class:`ParameterError` naming the first setting out of its range."""
        if self.transient_periods < 0:
            raise ParameterError("transient_periods", self.transient_periods, "an integer ≥ 0")
        if self.record_periods < 20:
            raise ParameterError("periods", self.record_periods, "an integer ≥ 20")
        if self.steps_per_period < 8:
            raise ParameterError("steps_per_period", self.steps_per_period, "an integer ≥ 8")
        if self.lyapunov_periods < 0:
            raise ParameterError("lyapunov", self.lyapunov_periods, "an integer ≥ 0")
        if not self.max_step > 0.0:
            raise ParameterError("max_step", self.max_step, "a positive step in τ")


@dataclass(frozen=True)
class Response:
    """A recorded response: ``states`` (n, 7) dimensionless after each step at times ``tau``
    (the time history: the record's last forcing periods, module docstring).
    """

    config: Mapping[str, Any]
    excitation_frequency: float
    steps_per_period: int
    """RK4 steps per mesh period used (``ResponseSettings`` refined to ``max_step``)."""
    forcing_cycles: int
    """Mesh periods per forcing period (``System.table_cycles``)."""
    tau: np.ndarray
    states: np.ndarray
    section: np.ndarray
    """(k, 2) Poincaré points (p, p') once per forcing period, the whole record."""
    spectrum: signals.Spectrum
    """Amplitude spectrum of p over the time history (mean removed), frequency in cycles per
    unit τ."""
    motion: signals.Motion
    """From the section, and from the largest Lyapunov exponent when computed."""
    lyapunov: float | None = None
    """Largest Lyapunov exponent per unit τ (Benettin, ``analysis.lyapunov.benettin_batch``)."""

    @property
    def dte(self) -> np.ndarray:
        """Dimensionless dynamic transmission error p at every step of the record."""
        return self.states[:, P]

    @property
    def dte_velocity(self) -> np.ndarray:
        """Its rate p′ (per unit τ)."""
        return self.states[:, P_VELOCITY]

    @property
    def amplitude(self) -> float:
        """Largest |p| of the time history (the paper's "magnitude of the amplitude",
        Figs. 18-20).
        """
        return float(np.max(np.abs(self.dte)))

    @property
    def peak_to_peak(self) -> float:
        """Peak-to-peak p over the time history."""
        return float(np.ptp(self.dte))

    def summary(self) -> str:
        """One line of ``key=value`` pairs: Ω, motion, period, amplitude, p range."""
        lle = "" if self.lyapunov is None else f"lyapunov={self.lyapunov:.6g} "
        return (f"excitation_frequency={self.excitation_frequency:.6g} "
                f"forcing_cycles={self.forcing_cycles} "
                f"motion={self.motion.kind} period={self.motion.period} {lle}"
                f"amplitude={self.amplitude:.6g} dte_min={self.dte.min():.6g} "
                f"dte_max={self.dte.max():.6g}")


def dynamic_response(cfg: Mapping[str, Any],
                     settings: ResponseSettings = ResponseSettings()) -> Response:
    """Integrate ``cfg`` from static equilibrium: transient, section over
    ``settings.record_periods`` forcing periods, time history of the last of them.
    """
    settings.check()
    system = build_system(cfg)
    omega = system.excitation_frequency
    if not omega > 0.0:
        raise ParameterError("excitation_frequency", omega, "Ω > 0")
    forcing = Forcing.of([system], settings.steps_per_period, settings.max_step)
    cycles, steps, dt = int(forcing.cycles[0]), int(forcing.steps[0]), float(forcing.dt[0])
    transient = int(forcing.steps_spanning(settings.transient_periods)[0])
    history = min(settings.record_periods, max(1, MAX_HISTORY_STEPS // steps))
    sparse = settings.record_periods - history    # section points before the time history
    if settings.lyapunov_periods > 0:              # both kernels at once on a cold cache
        ahead(benettin_warmup(system), batch_warmup(system))
    x, p, tables = system.initial_state(), system.params, system.tables
    early = np.empty((0, x.size))
    if sparse:
        early = run_batch(x, p, tables, dt, transient, sparse, steps)[0]
        x = early[-1]
    states = run_batch(x, p, tables, dt, 0 if sparse else transient, history * steps, 1)[0]
    if not (np.all(np.isfinite(states)) and np.all(np.isfinite(early))):
        raise NumericalError("the response diverged (state non-finite or beyond the limit)")
    tau = (transient + sparse * steps + 1 + np.arange(len(states))) * dt
    section = np.vstack([early, states[steps - 1::steps]])[:, [P, P_VELOCITY]]
    spectrum = signals.amplitude_spectrum(states[:, P], dt, detrend=True)
    lle = None
    if settings.lyapunov_periods > 0:
        align, average = (int(forcing.steps_spanning(n)[0])
                          for n in (LYAPUNOV_ALIGN_PERIODS, settings.lyapunov_periods))
        lle = float(benettin_batch(states[-1], p, tables, dt, model=system.model,
                                   n_transient_steps=align, n_steps=average)[0, 0])
    return Response(config=dict(cfg), excitation_frequency=omega,
                    steps_per_period=steps // cycles, forcing_cycles=cycles, tau=tau,
                    states=states, section=section, spectrum=spectrum,
                    motion=signals.classify_motion(section, lyapunov=lle), lyapunov=lle)
