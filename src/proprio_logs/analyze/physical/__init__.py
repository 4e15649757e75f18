"""Physical cross-check of a wheeled base: what the body did against what was commanded.

Today's check lives in `legacy` (hand-set thresholds); this package's modules replace it
piece by piece (issue 23).
"""

from proprio_logs.analyze.physical.legacy import (
    BLOCK_FRACTION,
    VELOCITY_SIGMAS,
    VELOCITY_SIGMAS_LOADED,
    WHEEL_STREAMS,
    BaseMotion,
    PhysicalCheck,
    _leaky_sum,
    _normalisers,
    _velocity_slip,
    axis_labels,
    base_motion,
    blocked_base,
    dated_by_load,
    load_onset,
    noise_floor,
    off_pattern,
    physical_check,
    physical_deviations,
    side_motion,
    wheel_currents,
    wheel_joints,
    wheel_load,
    wheel_sensors,
    wheels_from,
)

__all__ = [
    "BLOCK_FRACTION",
    "VELOCITY_SIGMAS",
    "VELOCITY_SIGMAS_LOADED",
    "WHEEL_STREAMS",
    "BaseMotion",
    "PhysicalCheck",
    "_leaky_sum",
    "_normalisers",
    "_velocity_slip",
    "axis_labels",
    "base_motion",
    "blocked_base",
    "dated_by_load",
    "load_onset",
    "noise_floor",
    "off_pattern",
    "physical_check",
    "physical_deviations",
    "side_motion",
    "wheel_currents",
    "wheel_joints",
    "wheel_load",
    "wheel_sensors",
    "wheels_from",
]
