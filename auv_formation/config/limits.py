"""The ranges this implementation accepts, beyond the scheme's own rules: names, magnitudes,
waits. Each bound says why it is where it is."""

from __future__ import annotations

import re

__all__ = [
    "COLUMN_SUFFIXES", "MAX_DISTURBANCE_SCALE", "MAX_DRIFT_FILTER_S", "MAX_DURATION_S",
    "MAX_GAIN",
    "MAX_MODEL_COEFFICIENT", "MAX_NAME_LENGTH", "MAX_SPEED", "MAX_SUBSTEPS", "MAX_WAIT_S",
    "MIN_DISCOVERY_S", "MIN_INPUT_WATCHDOG_S", "MIN_INPUT_WATCHDOG_STEPS", "MIN_MASS",
    "MIN_STEP_TIMEOUT_S", "POSITION_LIMIT", "RESERVED_NAMES", "RESOLUTION", "ROS_NAME"
]

#: a ROS name component (a follower's name)
ROS_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
#: longest follower name (characters): far below ROS 2's limits on the names derived from it
#: (topics and services such as /<f>/controller/set_parameters_atomically, 247 at most)
MAX_NAME_LENGTH = 64
#: follower names the graph or the outputs already use, and what for: a follower so named
#: would share its topics (/leader/path), its node names or a study's CSV column
RESERVED_NAMES: dict[str, str] = {
    "leader": "the leader's topics /leader/path and /leader/reference and its node /leader",
    "plant": "the plant simulator's node /plant",
    "recorder": "the recorder's node /recorder",
    "lockstep": "the lockstep topics /lockstep/ready, /lockstep/done, /lockstep/tick",
    "clock": "the /clock topic",
    "formation": "the viewer topics /formation/markers, /formation/poses, /formation/tf_static",
    "tf": "tf2's transform topic /tf",
    "tf_static": "tf2's static transform topic /tf_static",
    "diagnostics": "the /diagnostics topic",
    "rosout": "ROS 2's own /rosout topic",
    "parameter_events": "ROS 2's own /parameter_events topic",
    "total": "the wrench_total column of the sweep and Monte Carlo CSVs",
    "max": "the tail_rms_e1_max column of the sweep and Monte Carlo CSVs",
}
#: channel suffixes of the Monte Carlo CSV's per-follower columns (e1_0_<f>_<c>,
#: sigma_0_<f>_<c>): a follower named <g>_<c> would write another follower's column
COLUMN_SUFFIXES: tuple[str, ...] = ("x", "y", "z", "theta", "psi", "u", "v", "w", "q", "r")
#: the doubles at a scenario's positions (m) and angles (rad) must resolve RESOLUTION * kappa1:
#: the error (18) e1 = eta - x0 + P subtracts them and is measured against its bound, so the
#: rounding of that subtraction must stay far below it (kappa1 = 1 m: positions up to 9e9 m)
RESOLUTION = 1e-6
#: beyond this magnitude (m, rad) a failure of that rule is blamed on the large term (offset,
#: leader path), below it on a kappa1 too small
POSITION_LIMIT = 1e7
#: largest gain of the laws (19), (23) and of the observers (1/s, and the observers' powers
#: of 1/s): this implementation's range; with an error of 1 m a gain of 1e6 already commands
#: 1e6 m/s^2, and the law's powers of errors and of 1/(kappa^2 - e^2) stay far from overflow
MAX_GAIN = 1e6
#: longest time constant of the drift's low-pass (s): an hour, far beyond any disturbance a
#: feed-forward of it could still follow (a longer one is a drift the law never sees)
MAX_DRIFT_FILTER_S = 3600.0
#: largest body velocity of an initial state (m/s, rad/s): 10 m per 0.01 s step
MAX_SPEED = 1e3
#: largest magnitude of a Table A1 coefficient (kg, kg m^2, and their damping units) and the
#: smallest entry of the mass matrix (kg, kg m^2): keeps M sigma, M^-1 tau and C(sigma) sigma
#: finite and meaningful
MAX_MODEL_COEFFICIENT = 1e9
MIN_MASS = 1e-3
#: largest disturbance scale (-)
MAX_DISTURBANCE_SCALE = 1e3
#: simulation.duration upper bound (s): ROS builtin_interfaces/Time counts seconds in int32
MAX_DURATION_S = 2**31 - 1
#: simulation.plant_substeps upper bound (-)
MAX_SUBSTEPS = 1000
#: ros.step_timeout / ros.discovery_timeout bounds (s)
MIN_STEP_TIMEOUT_S = 0.1
MIN_DISCOVERY_S = 1.0
#: ros.input_watchdog lower bounds (s, steps): a live controller acknowledges every step it
#: computes, and its acknowledgements trail the free-running plant by the loop latency (p99
#: 9-95 ms measured on a loaded 2-core machine, docs/ros.md "Free-running"); the bound leaves
#: 5x the worst of those, and at least 10 steps whatever dt
MIN_INPUT_WATCHDOG_S = 0.5
MIN_INPUT_WATCHDOG_STEPS = 10
MAX_WAIT_S = 3600.0
