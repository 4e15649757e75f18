"""Every constant the learned physical check still has, in one frozen dataclass.

Each field says what it is and the measurement that set it. A body model file stores the
values it was fitted and calibrated with (`body_model.BodyMetadata.params`), so a file keeps
meaning what it meant when it was made.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class CheckParameters:
    command_taus_s: tuple[float, ...] = (0.15, 0.4, 0.8, 1.6)
    """Time constants (s) of the command's causal and anticausal filter bank (`body_model.features`):
    from the start latency (0.05-0.4 s) to an acceleration ramp (0.35 m/s at 0.3 m/s^2: 1.2 s)."""
    friction_rads: float = 0.3
    """Wheel speed (rad/s) over which the friction feature ``tanh(w / friction_rads)`` saturates
    (the wheels' creep speed at a move's ends)."""
    ridge: float = 1e-3
    """Ridge penalty of the least-squares fits, relative to each feature's mean square."""
    baseline_s: float = 21.0
    """Window (s) of the running median that removes the IMU's and the current sensors' drifting
    biases from their residuals (the gyro's bias wanders over tens of seconds on the simulator;
    a drag or a collision lasts 3-5 s)."""
    cusum_k: float = 1.0
    """The CUSUM's reference value (noise floors per step): it detects mean shifts above twice this."""
    false_alarms_per_h: float = 0.1
    """Target false-alarm rate of the calibrated threshold (the issue's 1 per 10 h of clean operation)."""
    gap_s: float = 0.5
    """Alarms of one channel closer than this merge into one deviation."""
    still_fraction: float = 0.25
    """The wheels count as stopped below this fraction of the command's expected motion."""
    loaded_sigmas: float = 3.0
    """A deviation loads the wheels where their current residual's median reaches this many noise floors."""
