"""A validated configuration turned into the arrays and objects the step functions use.

One :class:`Scenario` serves the in-process engine (all followers, vectorised) and every ROS
node (a row subset via :meth:`Scenario.rows`), so both paths run the same numbers.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from auv_formation.config import ScenarioConfig, validate
from auv_formation.config.thrusters import follower_layouts
from auv_formation.controller import BarrierGains
from auv_formation.governor_plan import follower_arrays
from auv_formation.leader import LeaderReference, Reference, leader_from_config, time_grid
from auv_formation.observers import FDO, FTDO, RSDASO, KernelObserver, Observer
from auv_formation.triggers import MESSAGE_MODES, TriggerParams
from auv_formation.triggers.filter import filter_gain
from auv_formation.triggers.layout import gate_rows, option_rows
from auv_formation.triggers.message import message_constants
from plant_sim.disturbance import Disturbance
from plant_sim.model import AUVParams

__all__ = ["SHARED_KEYS", "SHARED_SECTIONS", "Scenario", "build_observer", "build_scenario",
           "stack_scenarios"]


def build_observer(cfg: ScenarioConfig) -> Observer:
    """The observer named by ``observer.kind`` with its configured gains."""
    o = cfg.observer
    if o.kind == "rsdaso":
        return KernelObserver(RSDASO(a_bar=o.a_bar, b_bar=o.b_bar, mu=o.mu, eps=o.eps,
                                     gamma=o.gamma, switch=o.switch,
                                     switch_width=o.switch_width, dt=cfg.simulation.dt))
    if o.kind == "fdo":
        return KernelObserver(FDO(L=o.L, lam=o.fdo_lambda))
    return KernelObserver(FTDO(L=o.L, k=o.ftdo_k, h=o.ftdo_h))


def _rows(values: Sequence[float | tuple[float, ...]]) -> np.ndarray:
    return np.stack([np.broadcast_to(np.asarray(v, dtype=float), (5,)) for v in values])


def _channels(value: float | tuple[float, ...], n: int) -> np.ndarray:
    return np.broadcast_to(np.asarray(value, dtype=float), (n, 5)).copy()


@dataclass(frozen=True)
class Scenario:
    """Everything a run needs, as arrays with one row per follower."""

    config: ScenarioConfig
    names: tuple[str, ...]
    params: AUVParams
    leader: LeaderReference
    disturbance: Disturbance
    observer: Observer
    gains: BarrierGains
    trigger: TriggerParams
    offsets: np.ndarray  # (N, 5) m, rad
    eta0: np.ndarray  # (N, 5) m, rad
    sigma0: np.ndarray  # (N, 5) m/s, rad/s
    #: rows per group (a scenario of a batch: its followers stop together); None = one group
    groups: tuple[int, ...] | None = None
    noise_std: np.ndarray | None = None  # (N, 5) pose noise (m, rad); None = none
    noise_seed: np.ndarray | None = None  # (N,) seed of each row's noise
    row_ids: np.ndarray | None = None  # (N,) index of each row in its scenario (draws)
    link_seeds: np.ndarray | None = None  # (N,) seed of each row's link
    #: the plant's model of each row, (N, MODEL_SIZE) (model error: the controller keeps
    #: ``params``); None = ``params`` for every row
    plant_models: np.ndarray | None = None
    #: each row's disturbance coefficients (plant_sim.disturbance): const (N, 5), sin and cos
    #: (N, F, 5) on the frequencies of ``disturbance``; None = ``disturbance`` for every row
    dist_rows: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
    #: each row's packed thruster layout and governor, (N, A_ROWS, C)
    #: (:func:`auv_formation.governor_plan.follower_arrays`); None = unlimited input (the paper)
    act: np.ndarray | None = None

    def thruster_rows(self) -> np.ndarray:
        """(N, A_ROWS, C) a fresh copy of every row's thruster array, or (N, 0, 5) without
        thrusters (the kernels then apply the wrench as sent)."""
        if self.act is None:
            return np.zeros((self.n, 0, 5))
        return np.array(self.act, dtype=float)

    def row_models(self) -> np.ndarray:
        """(N, MODEL_SIZE) the plant's model vector of every row."""
        if self.plant_models is not None:
            return np.ascontiguousarray(self.plant_models)
        v = self.params.vector
        return np.ascontiguousarray(np.broadcast_to(v, (self.n, v.size)))

    def row_disturbances(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every row's disturbance coefficients (const, sin, cos)."""
        if self.dist_rows is not None:
            return tuple(np.ascontiguousarray(a) for a in self.dist_rows)  # type: ignore
        d, n = self.disturbance, self.n
        return (np.ascontiguousarray(np.broadcast_to(d.const, (n, 5))),
                np.ascontiguousarray(np.broadcast_to(d.a_sin, (n, *d.a_sin.shape))),
                np.ascontiguousarray(np.broadcast_to(d.a_cos, (n, *d.a_cos.shape))))

    @property
    def n(self) -> int:
        return len(self.names)

    @property
    def dt(self) -> float:
        return self.config.simulation.dt

    @property
    def steps(self) -> int:
        return self.config.simulation.steps

    @property
    def transport(self) -> str:
        return self.config.transport.mode

    @property
    def law_options(self) -> np.ndarray:
        """The law kernel's option vector (exponents, margin, v_d_dot choice)."""
        return self.gains.options(backward=self.config.controller.vd_dot == "backward")

    @property
    def group_sizes(self) -> tuple[int, ...]:
        return self.groups if self.groups is not None else (self.n,)

    def time_grid(self) -> np.ndarray:
        """``t_k = k dt`` for k = 0..K (s); every path evaluates references on this grid
        (:func:`auv_formation.leader.time_grid`)."""
        return time_grid(self.config.simulation)

    def references(self) -> Reference:
        """Leader reference on :meth:`time_grid`, each ``(K + 1, 5)``."""
        return self.leader(self.time_grid())

    def rows(self, index: int | Sequence[int]) -> Scenario:
        """The same scenario restricted to some followers (a node's view)."""
        idx = [index] if isinstance(index, int) else list(index)
        g, tp = self.gains, self.trigger
        return replace(
            self,
            names=tuple(self.names[i] for i in idx),
            gains=replace(g, kappa1=g.kappa1[idx], kappa2=g.kappa2[idx], b1=g.b1[idx],
                          c1=g.c1[idx], b2=g.b2[idx], c2=g.c2[idx]),
            trigger=replace(tp, **{k: getattr(tp, k)[idx] for k in TriggerParams.ROW_FIELDS
                                   if getattr(tp, k) is not None},
                            row_modes=None if tp.row_modes is None
                            else tuple(tp.row_modes[i] for i in idx)),
            offsets=self.offsets[idx],
            eta0=self.eta0[idx],
            sigma0=self.sigma0[idx],
            groups=None,
            noise_std=self.noise_std[idx],
            noise_seed=self.noise_seed[idx],
            row_ids=self.row_ids[idx],
            link_seeds=self.link_seeds[idx],
            plant_models=None if self.plant_models is None else self.plant_models[idx],
            dist_rows=None if self.dist_rows is None else tuple(a[idx] for a in self.dist_rows),
            act=None if self.act is None else self.act[idx],
        )


def build_scenario(cfg: ScenarioConfig, validate_config: bool = True) -> Scenario:
    """Arrays and objects for ``cfg`` (validated first unless told otherwise)."""
    if validate_config:
        validate(cfg)
    fs = cfg.followers
    n = len(fs)
    leader = leader_from_config(cfg.leader)
    c, t = cfg.controller, cfg.trigger
    ones = np.ones((n, 5))
    gains = BarrierGains(
        kappa1=_rows([f.kappa1 for f in fs]),
        kappa2=_rows([f.kappa2 for f in fs]),
        b1=c.b1 * ones, c1=c.c1 * ones, b2=c.b2 * ones, c2=c.c2 * ones,
        alpha=c.alpha, beta=c.beta, margin=c.saturation_margin, hold=c.hold,
        coupling_rate=c.coupling_rate, hold_alpha_only=c.hold_terms == "alpha",
        drift_gain=filter_gain(c.drift_filter, cfg.simulation.dt),
    )
    extra = {}
    filt = filter_gain(t.filter, cfg.simulation.dt)  # the trigger's low-pass (0: none)
    if t.mode in MESSAGE_MODES:  # the thresholds the laws give, once per scenario
        tol_u, tol_v, rule, gate = message_constants(
            _channels(t.tolerance, n), gains.kappa1, gains.kappa2, gains.b1, gains.c1,
            gains.b2, gains.c2, c.alpha, c.beta, t.sigma, t.lam, t.theta, t.eta0,
            t.dwell_steps, cfg.simulation.dt, filt, t.cap)
        extra = {"tol_u": tol_u, "tol_v": tol_v, "rule": rule, "gate": gate}
        resend = cfg.transport.delay_steps + 1 if cfg.transport.resend else 0
        if t.integral_reference == "raw" or resend:  # the integral rule decides on the raw
            extra["opts"] = option_rows(n, raw=t.integral_reference == "raw",  # u_bar
                                        resend_age=resend)
    elif filt > 0.0:
        extra = {"gate": gate_rows(n, filt=filt)}
    trig = TriggerParams(
        mode=t.mode, delta=_channels(t.delta, n), ell=_channels(t.ell, n),
        s1=_channels(t.s1, n), s2=_channels(t.s2, n), chi=_channels(t.chi, n), **extra,
    )
    offsets = _rows([f.offset for f in fs])
    x00 = leader(0.0).x0
    eta0 = x00 - offsets + _rows([f.initial_error for f in fs])
    return Scenario(
        config=cfg,
        names=tuple(f.name for f in fs),
        params=cfg.model,
        leader=leader,
        disturbance=(Disturbance.paper() if cfg.disturbance.kind == "paper"
                     else Disturbance()).scaled(cfg.disturbance.scale),
        observer=build_observer(cfg),
        gains=gains,
        trigger=trig,
        offsets=offsets,
        eta0=eta0,
        sigma0=_rows([f.initial_velocity for f in fs]),
        noise_std=_channels(cfg.sensors.pose_noise_std, n),
        noise_seed=np.full(n, cfg.sensors.seed, dtype=np.int64),
        row_ids=np.arange(n, dtype=np.int64),
        link_seeds=np.full(n, cfg.transport.seed, dtype=np.int64),
        act=follower_arrays(cfg, follower_layouts(cfg)),
    )


#: Configuration sections that every scenario of a batch must share.
SHARED_SECTIONS = ("simulation", "model", "leader", "observer")
#: Keys of other sections that must be equal too (what the loop shares: the disturbance's
#: frequencies, the link); the rest of those sections may differ per scenario.
SHARED_KEYS = (("disturbance", "kind"), ("transport", "mode"), ("transport", "drop_probability"),
               ("transport", "delay_steps"))


def stack_scenarios(scenarios: Sequence[Scenario]) -> tuple[Scenario, list[slice]]:
    """Many scenarios as the rows of one (batch run): followers are concatenated; trigger
    constants, gains, offsets, initial states, noise, seeds, the plant's model and the
    disturbance coefficients stay per row. Everything in :data:`SHARED_SECTIONS` and
    :data:`SHARED_KEYS`, the controller's exponents and options must be equal.
    Returns the stacked scenario and, per input, the slice of its rows."""
    first = scenarios[0]
    c0 = first.config
    for i, sc in enumerate(scenarios[1:], 1):
        for sec in SHARED_SECTIONS:
            if getattr(sc.config, sec) != getattr(c0, sec):
                raise ValueError(f"scenario {i} differs from scenario 0 in '{sec}'")
        for sec, key in SHARED_KEYS:
            if getattr(getattr(sc.config, sec), key) != getattr(getattr(c0, sec), key):
                raise ValueError(f"scenario {i} differs from scenario 0 in '{sec}.{key}'")
        a, b = sc.config.controller, c0.controller
        if (a.alpha, a.beta, a.vd_dot, a.on_violation, a.saturation_margin, a.pose, a.hold,
                a.link_delay_steps, a.coupling_rate, a.hold_terms) != (
                    b.alpha, b.beta, b.vd_dot, b.on_violation, b.saturation_margin, b.pose,
                    b.hold, b.link_delay_steps, b.coupling_rate, b.hold_terms):
            raise ValueError(f"scenario {i} differs from scenario 0 in the controller options")
    slices, start = [], 0
    for sc in scenarios:
        slices.append(slice(start, start + sc.n))
        start += sc.n

    def cat(get: Callable[[Scenario], np.ndarray]) -> np.ndarray:
        return np.concatenate([get(sc) for sc in scenarios])

    g0, t0 = first.gains, first.trigger
    modes = tuple(m for sc in scenarios for m in [sc.trigger.mode] * sc.n)
    gains = replace(g0, **{k: cat(lambda sc, k=k: getattr(sc.gains, k))
                           for k in ("kappa1", "kappa2", "b1", "c1", "b2", "c2")})
    def trigger_rows(k: str) -> np.ndarray | None:
        if all(getattr(sc.trigger, k) is None for sc in scenarios):
            return None
        return np.concatenate([np.zeros((sc.n, 5)) if getattr(sc.trigger, k) is None
                               else getattr(sc.trigger, k) for sc in scenarios])

    trig = replace(t0, **{k: trigger_rows(k) for k in TriggerParams.ROW_FIELDS},
                   mode=modes[0] if len(set(modes)) == 1 else "mixed",
                   row_modes=None if len(set(modes)) == 1 else modes)
    names = tuple(f"{i}/{n}" for i, sc in enumerate(scenarios) for n in sc.names)
    if len({sc.act is None for sc in scenarios}) > 1:
        raise ValueError("scenarios with and without thrusters cannot share a batch")
    act = None
    if first.act is not None:
        width = max(sc.act.shape[2] for sc in scenarios)  # type: ignore[union-attr]
        act = np.concatenate([np.pad(sc.act, ((0, 0), (0, 0), (0, width - sc.act.shape[2])))
                              for sc in scenarios])  # type: ignore[union-attr]
    stacked = replace(first, names=names, gains=gains, trigger=trig,
                      offsets=cat(lambda sc: sc.offsets), eta0=cat(lambda sc: sc.eta0),
                      sigma0=cat(lambda sc: sc.sigma0),
                      groups=tuple(sc.n for sc in scenarios),
                      noise_std=cat(lambda sc: sc.noise_std),
                      noise_seed=cat(lambda sc: sc.noise_seed),
                      row_ids=cat(lambda sc: sc.row_ids),
                      link_seeds=cat(lambda sc: sc.link_seeds),
                      plant_models=cat(lambda sc: sc.row_models()), act=act,
                      dist_rows=tuple(np.concatenate([sc.row_disturbances()[i]
                                                      for sc in scenarios]) for i in range(3)))
    return stacked, slices
