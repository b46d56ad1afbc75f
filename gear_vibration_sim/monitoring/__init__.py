"""Condition monitoring of a gear from a vibration signal and its shaft angle (no ROS).

Signal processing that knows nothing of the model: it needs samples evenly spaced in time, the
angle of the monitored gear at each sample, and the gear's number of teeth.

- :mod:`.angle`: the unwrapped shaft angle from a wrapped angle channel or tachometer pulses;
- :mod:`.tsa`: angular resampling, time-synchronous average, regular / residual / difference
  signals;
- :mod:`.indicators`: RMS, kurtosis, crest factor, FM0, FM4, NA4, M6A, energy ratio, sideband
  level and amplitude (Zakrajsek et al., NASA TM-105950, 1993; Lebold et al., 2000);
- :mod:`.blocks`: :class:`BlockMonitor`, the incremental pipeline (feed chunks of samples,
  get each block of N revolutions' indicators), used by ``gear-vibration-sim monitor``;
- :mod:`.envelope`: band-passed Hilbert envelope spectrum;
- :mod:`.synthetic`: a gear signal of known content for checks.

See docs/monitoring.md.
"""

from gear_vibration_sim.monitoring.blocks import FIELDS, Block, BlockMonitor, monitor_signal
from gear_vibration_sim.monitoring.indicators import NAMES, Indicators

__all__ = ["FIELDS", "NAMES", "Block", "BlockMonitor", "Indicators", "monitor_signal"]
