"""Every rule of the scheme a configuration must satisfy (docs/equations.md §§1-7), checked at
load time so that a bad value fails with one line naming the key, the value and the rule
(:class:`~auv_formation.config.parsing.ConfigError`), never deep in a step."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from auv_formation.config.limits import (
    COLUMN_SUFFIXES,
    MAX_DISTURBANCE_SCALE,
    MAX_DRIFT_FILTER_S,
    MAX_DURATION_S,
    MAX_GAIN,
    MAX_MODEL_COEFFICIENT,
    MAX_NAME_LENGTH,
    MAX_SPEED,
    MAX_SUBSTEPS,
    MAX_WAIT_S,
    MIN_DISCOVERY_S,
    MIN_INPUT_WATCHDOG_S,
    MIN_INPUT_WATCHDOG_STEPS,
    MIN_MASS,
    MIN_STEP_TIMEOUT_S,
    POSITION_LIMIT,
    RESERVED_NAMES,
    RESOLUTION,
    ROS_NAME,
)
from auv_formation.config.parsing import (
    ConfigError,
)
from auv_formation.config.schema import (
    FollowerConfig,
    PerChannel,
    ScenarioConfig,
)
from auv_formation.config.thrusters import validate_thrusters
from auv_formation.triggers.registry import MESSAGE_MODES
from plant_sim.params import THETA_LIMIT

__all__ = ["validate"]


def _per_channel(value: float | tuple[float, ...]) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    return arr if arr.ndim else np.broadcast_to(arr, (5,))


def _require(cond: bool, key: str, value: object, rule: str) -> None:
    if not cond:
        raise ConfigError(key, value, rule)


def _check_each(key: str, value: PerChannel, ok: Any, rule: str) -> None:
    arr = _per_channel(value)
    for j, v in enumerate(arr):
        if not ok(v):
            shown_key = f"{key}[{j}]" if isinstance(value, tuple) else key
            raise ConfigError(shown_key, float(v), rule)


def _is_hurwitz(g: tuple[float, float, float]) -> bool:
    """Whether N = [[-g1,1,0],[-g2,0,1],[-g3,0,0]] is Hurwitz: its characteristic polynomial
    s^3 + g1 s^2 + g2 s + g3 has all roots in the open left half-plane iff g1, g2, g3 > 0 and
    g1 g2 > g3 (Routh-Hurwitz; exact, and no eigenvalue computation to overflow)."""
    g1, g2, g3 = g
    return g1 > 0 and g2 > 0 and g3 > 0 and g1 * g2 > g3


def validate(cfg: ScenarioConfig, kernels: bool = True) -> ScenarioConfig:
    """Check every rule of docs/equations.md §§1-7 that a value must satisfy; return ``cfg``
    unchanged.

    ``kernels=False`` leaves out the two rules that evaluate the compiled core (the initial
    state against the laws (19)/(24) and the thrusters' feasibility): a node process that
    computes nothing (leader, recorder) then loads no compiler, ~65 MB less; the launcher and
    every computing node check them."""
    s = cfg.simulation
    _require(s.dt > 0, "simulation.dt", s.dt, "must be > 0 (s)")
    _require(s.dt >= 1e-9, "simulation.dt", s.dt,
             "must be >= 1e-9 s: time stamps are whole nanoseconds")
    _require(s.duration > 0, "simulation.duration", s.duration, "must be > 0 (s)")
    _require(s.duration <= MAX_DURATION_S, "simulation.duration", s.duration,
             f"must be <= {MAX_DURATION_S} s (68 years): ROS time stamps count seconds in "
             "32 bits")
    _require(s.dt <= s.duration, "simulation.dt", s.dt,
             f"must be <= simulation.duration = {s.duration!r} s (a run has at least one step)")
    ratio = s.duration / s.dt
    _require(abs(ratio - round(ratio)) < 1e-9 * max(1.0, ratio), "simulation.duration",
             s.duration, f"T/dt must be an integer (got {ratio:.6g} with dt = {s.dt!r})")
    _require(abs(s.dt * 1e9 - round(s.dt * 1e9)) < 1e-6, "simulation.dt", s.dt,
             "must be a whole number of nanoseconds")
    _require(s.plant_substeps >= 1, "simulation.plant_substeps", s.plant_substeps, "must be >= 1")
    _require(s.plant_substeps <= MAX_SUBSTEPS, "simulation.plant_substeps", s.plant_substeps,
             f"must be <= {MAX_SUBSTEPS}: each sub-step is one RK4 step of the whole model, so "
             "the run time grows with it, and at dt/1000 RK4's error is already far below "
             "double precision")
    K = s.steps

    for name in ("m", "I_y", "I_z"):
        _require(getattr(cfg.model, name) > 0, f"model.{name}", getattr(cfg.model, name),
                 "must be > 0")
    _require(bool(np.all(cfg.model.mass_diag > 0)), "model", "mass matrix",
             "M = diag(m - X_udot, ...) must be positive definite")
    _check_model_ranges(cfg)
    _require(abs(cfg.disturbance.scale) <= MAX_DISTURBANCE_SCALE, "disturbance.scale",
             cfg.disturbance.scale, f"must be within +-{MAX_DISTURBANCE_SCALE:g} (-)")

    ld = cfg.leader
    if ld.kind == "serpentine":
        _require(math.isfinite(ld.speed) and ld.speed > 0, "leader.speed", ld.speed,
                 "must be > 0 (m/s) for a serpentine: its yaw follows the horizontal tangent")

    o = cfg.observer
    from auv_formation.observers.exponents import exponents

    a, b = exponents(o.a_bar, o.b_bar)
    for i, ai in enumerate(a, 1):
        _require(0 < ai < 1, "observer.a_bar", o.a_bar,
                 f"a_{i} = {i}*a_bar - {i - 1} = {ai:.6g} must be in (0, 1)")
    for i, bi in enumerate(b, 1):
        _require(bi > 1, "observer.b_bar", o.b_bar,
                 f"b_{i} = {i}*b_bar - {i - 1} = {bi:.6g} must be > 1")
    _require(_is_hurwitz(o.mu), "observer.mu", o.mu,
             "N1 = [[-mu1,1,0],[-mu2,0,1],[-mu3,0,0]] must be Hurwitz")
    _require(_is_hurwitz(o.eps), "observer.eps", o.eps,
             "N2 = [[-eps1,1,0],[-eps2,0,1],[-eps3,0,0]] must be Hurwitz")
    _require(o.gamma > 0, "observer.gamma", o.gamma, "must be > 0")
    for k in ("mu", "eps", "gamma", "L", "fdo_lambda", "ftdo_k", "ftdo_h"):
        _check_each(f"observer.{k}", getattr(o, k), lambda v: v <= MAX_GAIN, _GAIN_RULE)
    _require(o.switch_width > 0, "observer.switch_width", o.switch_width, "must be > 0")
    _require(o.L > 0, "observer.L", o.L, "must be > 0")
    for k in ("fdo_lambda", "ftdo_k"):
        _check_each(f"observer.{k}", getattr(o, k), lambda v: v > 0, "must be > 0")
    _require(o.ftdo_h >= 0, "observer.ftdo_h", o.ftdo_h, "must be >= 0")

    c = cfg.controller
    _require(0 < c.alpha < 1, "controller.alpha", c.alpha, "must be in (0, 1)")
    _require(c.beta > 1, "controller.beta", c.beta, "must be > 1")
    for k in ("b1", "c1", "b2", "c2"):
        _require(getattr(c, k) > 0, f"controller.{k}", getattr(c, k), "must be > 0")
        _require(getattr(c, k) <= MAX_GAIN, f"controller.{k}", getattr(c, k), _GAIN_RULE)
    _require(0 < c.saturation_margin < 1, "controller.saturation_margin", c.saturation_margin,
             "must be in (0, 1)")
    _require(math.isfinite(c.hold) and c.hold >= 0, "controller.hold", c.hold,
             "must be >= 0 (s)")
    _require(math.isfinite(c.coupling_rate) and c.coupling_rate >= 0,
             "controller.coupling_rate", c.coupling_rate,
             "must be >= 0 (1/s): the cap on the cross term's rate (0 = the paper's)")
    _require(math.isfinite(c.drift_filter) and 0 <= c.drift_filter <= MAX_DRIFT_FILTER_S,
             "controller.drift_filter", c.drift_filter,
             f"must be in [0, {MAX_DRIFT_FILTER_S:g}] (s): the low-pass's time constant "
             "(0 = off)")
    _require(c.link_delay_steps >= 0, "controller.link_delay_steps", c.link_delay_steps,
             "must be >= 0 (steps)")
    _require(c.link_delay_steps < K, "controller.link_delay_steps", c.link_delay_steps,
             f"must be < the run's {K} steps")
    _require(c.link_delay_steps == 0 or cfg.transport.mode == "wrench",
             "controller.link_delay_steps", c.link_delay_steps,
             "a delay model needs transport.mode: wrench")

    t = cfg.trigger
    _check_each("trigger.ell", t.ell, lambda v: 0 < v < 1, "must be in (0, 1)")
    for k in ("delta", "chi", "s1", "s2", "tolerance"):
        _check_each(f"trigger.{k}", getattr(t, k), lambda v: v > 0, "must be > 0")
    _require(0 <= t.sigma < 1, "trigger.sigma", t.sigma, "must be in [0, 1)")
    _require(0 <= t.dwell_steps < K, "trigger.dwell_steps", t.dwell_steps,
             f"must be >= 0 and < the run's {K} steps")
    _require(math.isfinite(t.lam) and t.lam > 0, "trigger.lam", t.lam, "must be > 0 (1/s)")
    _require(t.lam * s.dt <= 700.0, "trigger.lam", t.lam,
             f"must be <= 700/dt = {700.0 / s.dt:.4g} 1/s (exp(lam dt) must be representable)")
    _require(math.isfinite(t.eta0) and t.eta0 >= 0, "trigger.eta0", t.eta0, "must be >= 0")
    _require(math.isfinite(t.filter) and t.filter >= 0, "trigger.filter", t.filter,
             "must be >= 0 (s): the time constant of the trigger's low-pass (0 = off)")
    _require(t.filter <= s.duration, "trigger.filter", t.filter,
             f"must be <= simulation.duration = {s.duration!r} s")
    _require(math.isfinite(t.cap) and t.cap >= 0, "trigger.cap", t.cap,
             "must be >= 0 (a multiple of the acceleration tolerance; 0 = off)")
    _require(t.integral_reference == "filtered" or (t.mode == "integral" and t.filter > 0),
             "trigger.integral_reference", t.integral_reference,
             "raw needs trigger.mode: integral and trigger.filter > 0 (without the low-pass "
             "the raw u_bar is what the rule integrates anyway)")
    theta_min = math.expm1(t.lam * s.dt) / t.lam
    _require(math.isfinite(t.theta) and t.theta >= theta_min, "trigger.theta", t.theta,
             f"must be >= (exp(lam dt) - 1)/lam = {theta_min:.4g} s (keeps the budget >= 0)")

    tr = cfg.transport
    _require(0 <= tr.drop_probability < 1, "transport.drop_probability", tr.drop_probability,
             "must be in [0, 1)")
    _require(tr.delay_steps >= 0, "transport.delay_steps", tr.delay_steps, "must be >= 0")
    _require(tr.delay_steps < K, "transport.delay_steps", tr.delay_steps,
             f"must be < the run's {K} steps: a longer delay delivers nothing during the run")
    _require(tr.seed >= 0, "transport.seed", tr.seed,
             "must be a non-negative integer (the seed of the link's random loss)")
    _require(tr.seed < 2**63, "transport.seed", tr.seed, "must be < 2**63")
    _require(not tr.resend or (tr.mode == "wrench" and (t.mode in MESSAGE_MODES
                                                        or t.mode == "time")),
             "transport.resend", tr.resend, "true needs transport.mode: wrench and a "
             f"whole-message trigger.mode ({', '.join(MESSAGE_MODES)}; time-triggered "
             "control, which sends every step, has nothing to resend): a resend is a fresh "
             "event of the whole wrench")

    sn = cfg.sensors
    _check_each("sensors.pose_noise_std", sn.pose_noise_std, lambda v: 0 <= v <= 10.0,
                "must be in [0, 10] (m, rad): a standard deviation")
    _require(0 <= sn.seed < 2**63, "sensors.seed", sn.seed,
             "must be a non-negative integer below 2**63 (the seed of the pose noise)")

    m = cfg.metrics
    for k in ("observer_band_x", "observer_band_v"):
        _require(getattr(m, k) > 0, f"metrics.{k}", getattr(m, k), "must be > 0")
    _require(0 < m.tail_fraction <= 1, "metrics.tail_fraction", m.tail_fraction,
             "must be in (0, 1]")
    _require(math.floor(K * (1.0 - m.tail_fraction)) < K, "metrics.tail_fraction",
             m.tail_fraction, f"too small: the tail, steps floor(K (1 - tail_fraction)) to "
             f"K = {K}, must hold at least one step (1 - tail_fraction rounds to 1 below "
             "1.1e-16)")
    r = cfg.ros
    _require(r.step_timeout > 0, "ros.step_timeout", r.step_timeout, "must be > 0 (s)")
    _require(r.step_timeout >= MIN_STEP_TIMEOUT_S, "ros.step_timeout", r.step_timeout,
             f"must be >= {MIN_STEP_TIMEOUT_S:g} s: the watchdog looks every 0.1 s, and a "
             "shorter wait fails on any scheduling hiccup")
    _require(r.discovery_timeout > 0, "ros.discovery_timeout", r.discovery_timeout,
             "must be > 0 (s)")
    _require(r.discovery_timeout >= MIN_DISCOVERY_S, "ros.discovery_timeout",
             r.discovery_timeout, f"must be >= {MIN_DISCOVERY_S:g} s: starting the node "
             "processes and DDS discovery of the graph take seconds")
    floor_s = max(MIN_INPUT_WATCHDOG_S, MIN_INPUT_WATCHDOG_STEPS * cfg.simulation.dt)
    _require(r.input_watchdog == 0 or r.input_watchdog >= floor_s,
             "ros.input_watchdog", r.input_watchdog,
             f"must be 0 (off) or >= {floor_s:g} s (max({MIN_INPUT_WATCHDOG_S:g} s, "
             f"{MIN_INPUT_WATCHDOG_STEPS} dt)): a live controller acknowledges every step it "
             "computes, up to ~0.1 s behind the plant under load, and must never be cut")
    _require(math.isfinite(r.viewer_period) and r.viewer_period > 0, "ros.viewer_period",
             r.viewer_period, "must be > 0 and finite (s of simulated time)")
    for k in ("step_timeout", "discovery_timeout", "input_watchdog"):
        _require(getattr(r, k) <= MAX_WAIT_S, f"ros.{k}", getattr(r, k),
                 f"must be <= {MAX_WAIT_S:g} s: a longer wait is a hang, not a timeout")

    _require(len(cfg.followers) >= 1, "followers", [], "at least one follower is required")
    _check_names(cfg)
    for i, f in enumerate(cfg.followers):
        key = f"followers[{i}]"
        _check_each(f"{key}.kappa1", f.kappa1, lambda v: v > 0, "must be > 0")
        _check_each(f"{key}.kappa2", f.kappa2, lambda v: v > 0, "must be > 0")
        for j, v in enumerate(f.initial_velocity):
            _require(abs(v) <= MAX_SPEED, f"{key}.initial_velocity[{j}]", float(v),
                     f"must be within +-{MAX_SPEED:g} (m/s, rad/s): {MAX_SPEED * s.dt:g} m per "
                     "step, far beyond any vehicle")
    _check_positions(cfg)
    if kernels:
        _check_initial_state(cfg)
    validate_thrusters(cfg, kernels)  # the thrusters section and feasibility (config/thrusters.py)
    return cfg


_GAIN_RULE = (f"must be <= {MAX_GAIN:g} (this implementation's range of gains: with an error "
              f"of 1 m it commands {MAX_GAIN:g} m/s^2, and the laws' powers stay far from "
              "overflow)")


def _check_names(cfg: ScenarioConfig) -> None:
    """Follower names: ROS name components, not reserved, unique, and not colliding with
    another follower's derived names (the Monte Carlo CSV's per-channel columns)."""
    names = [f.name for f in cfg.followers]
    for i, name in enumerate(names):
        key = f"followers[{i}].name"
        _require(isinstance(name, str) and bool(ROS_NAME.fullmatch(name)), key, name,
                 "must be a ROS name component: a letter, then letters, digits or _ (no "
                 "spaces, slashes or other characters)")
        _require(len(name) <= MAX_NAME_LENGTH, key, name,
                 f"must be at most {MAX_NAME_LENGTH} characters (it names topics and nodes)")
        why = RESERVED_NAMES.get(name)
        _require(why is None, key, name, f"is reserved: the name is used by {why}")
        _require(name not in names[:i], key, name,
                 f"follower names must be unique (followers[{names.index(name)}] has it)")
    for i, name in enumerate(names):
        for k, other in enumerate(names):
            for c in COLUMN_SUFFIXES:
                _require(name != f"{other}_{c}", f"followers[{i}].name", name,
                         f"collides with followers[{k}].name = {other!r}: the study columns "
                         f"e1_0_{other}_{c} (channel {c} of {other}) and e1_0_{name} (this "
                         "follower) would be one column")


def _path_extent(cfg: ScenarioConfig) -> list[tuple[str, float, float, int]]:
    """The terms of the leader path's |x0_j(t)| over the run, per parameter: (key, its value,
    the term's bound, channel j); their sum per channel bounds |x0_j| in [0, T]
    (docs/equations.md §7; auv_formation/leader.py)."""
    ld, T = cfg.leader, cfg.simulation.duration
    if ld.kind in ("helix", "circle"):
        out = [("leader.radius", ld.radius, 2.0 * abs(ld.radius), 0),
               ("leader.radius", ld.radius, 2.0 * abs(ld.radius), 1),
               ("leader.omega", ld.omega, abs(ld.omega) * T, 4)]
        if ld.kind == "helix":
            out.append(("leader.climb_rate", ld.climb_rate, abs(ld.climb_rate) * T, 2))
        return out
    if ld.kind == "line":
        out = [(f"leader.start[{j}]", ld.start[j], abs(ld.start[j]), j) for j in range(3)]
        return [*out, ("leader.speed", ld.speed, abs(ld.speed) * T, 0),
                ("leader.speed", ld.speed, abs(ld.speed) * T, 1),
                ("leader.climb_rate", ld.climb_rate, abs(ld.climb_rate) * T, 2),
                ("leader.heading", ld.heading, abs(ld.heading), 4)]
    return [("leader.speed", ld.speed, abs(ld.speed) * T, 0),
            ("leader.amplitude", ld.amplitude, abs(ld.amplitude), 1),
            ("leader.depth_amplitude", ld.depth_amplitude, abs(ld.depth_amplitude), 2)]


def _check_positions(cfg: ScenarioConfig) -> None:
    """The doubles at the scenario's positions and angles must resolve RESOLUTION * kappa1 in
    the error (18) e1 = eta - x0 + P: an offset of 1e300 made eta - x0 + P exactly 0 whatever
    the initial error (its tail RMS read 0.00). The key named is the largest term (the
    offset, the leader path parameter) when it is beyond POSITION_LIMIT, else kappa1."""
    unit = ("m", "m", "m", "rad", "rad")
    terms: list[list[tuple[str, float, float]]] = [[] for _ in range(5)]
    for key, value, bound, j in _path_extent(cfg):
        terms[j].append((key, float(value), bound))
    for i, f in enumerate(cfg.followers):
        k1 = _per_channel(f.kappa1)
        for j in range(5):
            lead = max(terms[j], key=lambda t: t[2], default=("leader", 0.0, 0.0))
            reach = sum(t[2] for t in terms[j])
            off = float(f.offset[j])
            magnitude = reach + 2.0 * abs(off) + k1[j]
            step = float(np.spacing(magnitude))
            if step <= RESOLUTION * k1[j]:
                continue
            what = (f"poses up to {magnitude:.4g} {unit[j]} in channel {j} (leader path and "
                    f"offset), where doubles are {step:.2g} {unit[j]} apart, more than "
                    f"{RESOLUTION:g} kappa1 = {RESOLUTION * k1[j]:.2g}: e1 = eta - x0 + P "
                    "cannot resolve the errors it measures")
            if magnitude <= POSITION_LIMIT:
                raise ConfigError(_kappa_key(f, i, j, "kappa1"), float(k1[j]),
                                  f"is too small for {what}")
            if 2.0 * abs(off) >= lead[2]:
                raise ConfigError(f"followers[{i}].offset[{j}]", off, f"gives {what} (at "
                                  "1e300 every initial error becomes exactly 0)")
            raise ConfigError(lead[0], lead[1], f"takes the leader {lead[2]:.4g} {unit[j]} "
                              f"away over the run, which gives {what}")


def _kappa_key(f: FollowerConfig, i: int, j: int, name: str) -> str:
    return f"followers[{i}].{name}" + (f"[{j}]" if isinstance(getattr(f, name), tuple) else "")


def _check_model_ranges(cfg: ScenarioConfig) -> None:
    """Table A1 coefficients within +-MAX_MODEL_COEFFICIENT, mass matrix entries >= MIN_MASS."""
    from dataclasses import fields

    for fl in fields(cfg.model):
        v = getattr(cfg.model, fl.name)
        if fl.name in ("buoyancy_ratio", "BG"):
            continue
        _require(abs(v) <= MAX_MODEL_COEFFICIENT, f"model.{fl.name}", v,
                 f"must be within +-{MAX_MODEL_COEFFICIENT:g} (SI units of Table A1): larger "
                 "coefficients overflow M sigma and C(sigma) sigma")
    names = ("m - X_udot", "m - Y_vdot", "m - Z_wdot", "I_y - M_qdot", "I_z - N_rdot")
    for n, v in zip(names, cfg.model.mass_diag, strict=True):
        _require(v >= MIN_MASS, "model", f"{n} = {v:g}",
                 f"every entry of M must be >= {MIN_MASS:g} (kg, kg m^2): M^-1 tau of a "
                 "smaller one is no longer a meaningful acceleration")


def _check_initial_state(cfg: ScenarioConfig) -> None:
    """|e1(0)| < kappa1, |e2(0)| < kappa2 (with v_hat(0) = 0) and theta(0) away from +-pi/2:
    the rule of :mod:`auv_formation.initial_state`, which the Monte Carlo draws use too."""
    from auv_formation.controller import virtual_control
    from auv_formation.initial_state import InitialState

    for i, f in enumerate(cfg.followers):
        key = f"followers[{i}]"
        rule = InitialState(cfg, i)
        k1, k2, gains = rule.kappa1, rule.kappa2, rule.gains
        e1 = np.asarray(f.initial_error, dtype=float)
        for j in range(5):
            _require(abs(e1[j]) < k1[j], f"{key}.initial_error[{j}]", float(e1[j]),
                     f"|e1(0)| must be < kappa1 = {k1[j]:g} (barrier, Eq. (24))")
        theta0 = rule.theta_0(e1)
        _require(abs(theta0) < THETA_LIMIT, f"{key}.initial_error[3]", float(e1[3]),
                 f"theta(0) = {theta0:.4g} rad must be inside +-{THETA_LIMIT:.4g} rad, "
                 f"{math.pi / 2 - THETA_LIMIT:.3g} rad away from +-pi/2, where R(eta) is "
                 "singular")
        e20 = rule.e2_0(e1)
        for j in range(5):
            _require(abs(e20[j]) < k2[j], f"{key}.initial_error[{j}]", float(e1[j]),
                     f"gives |e2(0)| = {abs(e20[j]):.4g} >= kappa2 = {k2[j]:g} "
                     "(with v_hat(0) = 0; barrier, Eq. (24))")
        if cfg.trigger.mode in MESSAGE_MODES:
            tol = _per_channel(cfg.trigger.tolerance)
            for j in range(5):
                _require(tol[j] < k1[j], "trigger.tolerance", float(tol[j]),
                         f"must be < kappa1 = {k1[j]:g} of {key} channel {j}")
            with np.errstate(all="ignore"):
                tol_v = -virtual_control(tol[None, :], np.zeros(5), gains)[0]
            for j in range(5):
                _require(tol_v[j] < k2[j], "trigger.tolerance", float(tol[j]),
                         f"gives a velocity tolerance (law (19) at e1 = tolerance) "
                         f"{tol_v[j]:.4g} >= kappa2 = {k2[j]:g} of {key} channel {j}")
