"""The scenario's schema: one frozen dataclass per section of the YAML file, with each field's
default and unit (``docs/config.md`` is generated from these classes). The rules a value must
satisfy are in :mod:`auv_formation.config.rules`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from auv_formation.config.thrusters import ThrustersConfig
from auv_formation.triggers.registry import DEFAULT_MODE, TriggerMode
from plant_sim.params import AUVParams

__all__ = [
    "ControllerConfig", "DisturbanceConfig", "FollowerConfig", "LeaderConfig", "MetricsConfig",
    "ObserverConfig", "PerChannel", "RosConfig", "ScenarioConfig", "SensorsConfig",
    "SimulationConfig", "TransportConfig", "TriggerConfig", "Vec3", "Vec5"
]

Vec5 = tuple[float, float, float, float, float]
Vec3 = tuple[float, float, float]
PerChannel = float | Vec5


@dataclass(frozen=True)
class SimulationConfig:
    """dt: step of the observer/controller/trigger loop (s); duration: horizon T (s);
    plant_substeps: RK4 sub-steps per dt (-)."""

    dt: float = 0.01  # s
    duration: float = 300.0  # s
    plant_substeps: int = 1

    @property
    def steps(self) -> int:
        """Number of control steps K = T / dt."""
        return round(self.duration / self.dt)

    @property
    def dt_ns(self) -> int:
        """dt in integer nanoseconds (stamps are k * dt_ns, exact)."""
        return round(self.dt * 1e9)


@dataclass(frozen=True)
class DisturbanceConfig:
    """kind: ``paper`` (Section 4) or ``none``; scale multiplies it (-)."""

    kind: Literal["paper", "none"] = "paper"
    scale: float = 1.0


@dataclass(frozen=True)
class LeaderConfig:
    """Virtual leader path. helix/circle: radius (m), omega (rad/s), climb_rate (m/s);
    line: speed (m/s), heading (rad), climb_rate (m/s), start (m); serpentine: speed (m/s),
    amplitude (m), omega (rad/s), depth_amplitude (m), depth_omega (rad/s)."""

    kind: Literal["helix", "circle", "line", "serpentine"] = "helix"
    radius: float = 20.0  # m
    omega: float = 0.02  # rad/s
    climb_rate: float = 0.05  # m/s
    speed: float = 0.4  # m/s
    heading: float = 0.0  # rad
    start: Vec3 = (0.0, 0.0, 0.0)  # m
    amplitude: float = 10.0  # m
    depth_amplitude: float = 2.0  # m
    depth_omega: float = 0.01  # rad/s


@dataclass(frozen=True)
class ObserverConfig:
    """Observer choice and gains. RSDASO (11): a_bar, b_bar, mu, eps, gamma, switch.
    Baselines (docs/equations.md §6): L (bound on the disturbance rate), fdo_lambda, ftdo_k,
    ftdo_h."""

    kind: Literal["rsdaso", "fdo", "ftdo"] = "rsdaso"
    a_bar: float = 0.8
    b_bar: float = 1.2
    mu: Vec3 = (11.0, 26.0, 16.0)
    eps: Vec3 = (11.0, 26.0, 16.0)
    gamma: float = 5.0
    #: discretisation of gamma sgn(x~): the paper's explicit ``sgn``, ``tanh`` (boundary layer
    #: of width switch_width), ``implicit`` (backward Euler, set-valued sgn; docs/choices.md), or
    #: ``implicit_zoh`` (the same with the exact prediction of an input held over the step)
    switch: Literal["sgn", "tanh", "implicit", "implicit_zoh"] = "sgn"
    switch_width: float = 1e-3  # m
    L: float = 5.0
    fdo_lambda: Vec3 = (1.1, 1.5, 2.0)
    ftdo_k: Vec3 = (2.0, 2.12, 1.1)
    ftdo_h: float = 1.0


@dataclass(frozen=True)
class ControllerConfig:
    """Gains of (19) and (23) (1/s), exponents 0 < alpha < 1 < beta, which pose enters (18)
    (``measured`` or the observer's ``estimate``), and what to do when a barrier is crossed:
    ``stop`` the run, or ``saturate`` the error at (1 - margin) kappa."""

    alpha: float = 0.8
    beta: float = 1.2
    b1: float = 1.0
    c1: float = 1.0
    b2: float = 1.0
    c2: float = 2.0
    vd_dot: Literal["analytic", "backward"] = "analytic"
    #: the pose the law's error e1 (18) and the input's rotation use: the raw measurement (the
    #: paper), or the observer's estimate x_hat (filters sensor noise; docs/choices.md)
    pose: Literal["measured", "estimate"] = "measured"
    on_violation: Literal["stop", "saturate"] = "stop"
    saturation_margin: float = 1e-3
    #: hold T (s) for the implicit evaluation of the barrier terms of (19), (23) (an input
    #: that will be held T; docs/choices.md); 0 = the paper's explicit law
    hold: float = 0.0
    #: which barrier terms the hold applies to: ``both`` (the sig^alpha and sig^beta terms of
    #: (19), (23)) or ``alpha`` (only the sig^alpha term, whose gain is unbounded at zero; the
    #: sig^beta term, which alone grows without bound at the barrier, stays explicit)
    hold_terms: Literal["both", "alpha"] = "both"
    #: cap w_c (1/s) on the rate of the cross term e_bar of (23): the law uses w(e1) e_bar,
    #: w = 1/rho + (1 - 1/rho)|e1|/kappa1, rho = max(1, (kappa2/(kappa1 w_c))^2) (docs/choices.md);
    #: 0 = the paper's cross term
    coupling_rate: float = 0.0
    #: time constant tau_d (s) of a first-order low-pass through which law (23) sees the
    #: observer's drift (d_hat and the innovation terms of Eq. (11)): under pose noise the
    #: innovation carries most of the law's noise (docs/choices.md); 0 = off (the paper)
    drift_filter: float = 0.0
    #: delay (steps) the controller assumes on its wrench link: the observer integrates the
    #: wrench the plant holds after that delay, the trigger compares with the one last sent
    link_delay_steps: int = 0


@dataclass(frozen=True)
class TriggerConfig:
    """Trigger mode and constants of (20)-(22); per-channel values may be a number or a list
    of five. delta (-), ell in (0, 1), s1, s2, chi (m/s^2, rad/s^2).

    The whole-message modes (``vector``, ``integral``, ``dynamic``, ``lyapunov``;
    docs/choices.md) use ``tolerance`` (m, rad), the tracking error the trigger may cost,
    turned into the thresholds by the laws; ``dwell_steps``: no event within that many steps
    of the last (-); ``sigma`` in [0, 1): the Lyapunov rule's share (-); ``lam`` (1/s),
    ``theta`` (s), ``eta0`` (-): Girard's dynamic rule. ``filter`` (s): the time constant
    tau_f of a first-order low-pass through which every trigger sees the law's u_bar and e2
    and which it sends (beyond the paper, a remedy for pose noise; docs/choices.md); 0 = off.
    ``cap`` (-): a whole-message rule also fires when ``max_j |m_j| / tol_u,j`` reaches it,
    which bounds the mismatch the barrier argument needs (docs/choices.md); 0 = off.
    ``integral_reference``: what the integral rule integrates the held input's mismatch
    against, the input it sends (``filtered``: the low-pass with ``filter``, or u_bar) or the
    law's ``raw`` u_bar (with ``filter`` > 0: send the low-pass, decide on the raw law, whose
    noise averages out in the integral; docs/choices.md)."""

    mode: TriggerMode = DEFAULT_MODE  # auv_formation/triggers/registry.py
    delta: PerChannel = 0.1
    ell: PerChannel = (0.01, 0.02, 0.05, 0.03, 0.10)
    chi: PerChannel = 0.1
    s1: PerChannel = 0.01
    s2: PerChannel = 0.01
    tolerance: PerChannel = 5e-4  # m, rad (config/efficient.yaml's)
    dwell_steps: int = 0
    sigma: float = 0.5
    lam: float = 1.0  # 1/s
    theta: float = 1.0  # s
    eta0: float = 0.0
    filter: float = 0.0  # s
    cap: float = 0.0  # - (0 = off)
    #: what the integral rule integrates the held input's mismatch against: the input it sends
    #: (``filtered``), or the law's ``raw`` u_bar while it sends the low-pass (needs filter > 0)
    integral_reference: Literal["filtered", "raw"] = "filtered"


@dataclass(frozen=True)
class TransportConfig:
    """What a trigger sends and how the link behaves.

    mode: ``wrench`` (one WrenchStamped with all five channels per event, plant holds the
    body wrench) or ``channels`` (one message per fired channel, plant holds u_eq).
    drop_probability: seeded loss on the controller->plant link (-); delay_steps: delivery
    delay (steps); seed: RNG seed of the loss. resend: with a whole-message trigger, an event
    whose wrench the link lost is followed by a fresh event ``delay_steps + 1`` steps later,
    when the plant's next pose would carry the missing receipt (counted as a message;
    docs/choices.md, "Pose noise, loss and delay together"); time-triggered control, which
    sends every step, has nothing to resend.
    """

    mode: Literal["wrench", "channels"] = "wrench"
    drop_probability: float = 0.0
    delay_steps: int = 0
    seed: int = 0
    resend: bool = False


@dataclass(frozen=True)
class FollowerConfig:
    """One follower: name (a ROS name), formation offset P_i (m, rad), bounds kappa1 (m, rad)
    and kappa2 (m/s, rad/s), initial pose error e1(0) (m, rad) and body velocity sigma(0)."""

    name: str
    offset: Vec5
    kappa1: PerChannel
    kappa2: PerChannel
    initial_error: Vec5
    initial_velocity: Vec5 = (0.0, 0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class MetricsConfig:
    """Bands for settling times: pose error (m, rad) and velocity error (m/s, rad/s)."""

    observer_band_x: float = 1e-3
    observer_band_v: float = 2e-2
    tail_fraction: float = 0.5


@dataclass(frozen=True)
class SensorsConfig:
    """What the vehicles measure: the pose, with seeded Gaussian noise of standard deviation
    ``pose_noise_std`` per channel (m for x, y, z; rad for theta, psi), added where the plant
    publishes it (docs/equations.md §9). 0 = exact measurements (the paper's simulation)."""

    pose_noise_std: PerChannel = 0.0
    seed: int = 0


@dataclass(frozen=True)
class RosConfig:
    """ROS run settings: step_timeout (s) a lockstep wait may last; discovery_timeout (s);
    publish_truth: also publish the true state (for evaluation only); clock: ``sim``
    (lockstep on simulated time) or ``wall`` (free-running: the plant on a wall-clock timer
    at 1/dt, observer and controller on message arrival, nothing waits); on_intruder: what
    the plant does when a node that is not in the graph publishes on a topic it obeys
    (``stop`` the run, or ``report`` and keep going); input_watchdog (s of the plant's
    simulated time, free-running only): a follower whose controller has sent neither an
    acknowledgement nor an input for this long has its held input zeroed (thrusters off)
    until it is heard again, as a vehicle's command watchdog does; 0 turns it off (the last
    input is held for ever); viewer_period
    (s of simulated time): how often the plant publishes the viewer topics (markers,
    ``/formation/poses``, ``/<f>/tf``), rounded to whole steps; frames: the convention of
    the pose, truth and wrench messages, ``ned`` (earth ``world_ned`` north-east-down, body
    ``<f>/base_link_frd`` forward-right-down, the model's own) or ``enu`` (REP-103: earth
    ``world`` east-north-up, body ``<f>/base_link`` forward-left-up, for ROS stacks that
    expect it); the 5-DOF model stays NED/FRD either way."""

    step_timeout: float = 10.0  # s
    discovery_timeout: float = 30.0  # s
    publish_truth: bool = True
    clock: Literal["sim", "wall"] = "sim"
    on_intruder: Literal["stop", "report"] = "stop"
    input_watchdog: float = 2.0  # s
    viewer_period: float = 0.1  # s
    frames: Literal["ned", "enu"] = "ned"


@dataclass(frozen=True)
class ScenarioConfig:
    """A whole scenario (docs/equations.md §7 for ``config/paper.yaml``)."""

    followers: tuple[FollowerConfig, ...]
    name: str = "scenario"
    simulation: SimulationConfig = field(default_factory=SimulationConfig)
    model: AUVParams = field(default_factory=AUVParams)
    disturbance: DisturbanceConfig = field(default_factory=DisturbanceConfig)
    leader: LeaderConfig = field(default_factory=LeaderConfig)
    observer: ObserverConfig = field(default_factory=ObserverConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    trigger: TriggerConfig = field(default_factory=TriggerConfig)
    transport: TransportConfig = field(default_factory=TransportConfig)
    metrics: MetricsConfig = field(default_factory=MetricsConfig)
    sensors: SensorsConfig = field(default_factory=SensorsConfig)
    ros: RosConfig = field(default_factory=RosConfig)
    thrusters: ThrustersConfig = field(default_factory=ThrustersConfig)


# ----------------------------------------------------------------------------- rules
