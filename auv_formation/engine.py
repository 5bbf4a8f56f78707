"""In-process lockstep engine: every follower, vectorised, one step at a time.

The step order is the one the ROS graph follows (spec ros-graph "Lockstep")::

    plant pose x_k -> observer output (x_hat, v_hat, d_hat, drift)_k
                   -> controller: law (23) + trigger -> wrench if fired, applied u_eq_k
                   -> observer Euler step with u_eq_k;  plant RK4 to k+1 with the held input
"""

from __future__ import annotations

import sys
import time

import numpy as np

from auv_formation.config import ScenarioConfig
from auv_formation.event_controller import control_step, initial_hold
from auv_formation.result import SIGNALS, SimResult, Violation
from auv_formation.scenario import Scenario, build_scenario
from plant_sim.link import Link
from plant_sim.model import SingularAttitudeError
from plant_sim.plant import Plant

__all__ = ["simulate", "simulate_batch"]


def _progress(total: int, enabled: bool | None, desc: str):
    if enabled is None:
        enabled = sys.stderr.isatty() and total >= 5000
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="step", unit_scale=True, leave=False,
                mininterval=0.5)


def _violations(sc: Scenario, k: int, e1: np.ndarray, e2: np.ndarray,
                bad1: np.ndarray, bad2: np.ndarray) -> list[Violation]:
    out = []
    for err, e, bad, kap in ((1, e1, bad1, sc.gains.kappa1), (2, e2, bad2, sc.gains.kappa2)):
        for i, j in zip(*np.nonzero(bad), strict=True):
            out.append(Violation(sc.names[i], int(j), err, k, k * sc.dt, float(e[i, j]),
                                 float(kap[i, j])))
    return out


def simulate(
    config: ScenarioConfig | Scenario,
    progress: bool | None = None,
    signals: tuple[str, ...] = SIGNALS,
) -> SimResult:
    """Run a scenario in-process and record it.

    ``signals`` selects which per-step arrays are kept (all by default); ``progress`` shows a
    progress bar (default: when stderr is a terminal and the run is long).
    """
    sc = config if isinstance(config, Scenario) else build_scenario(config)
    cfg = sc.config
    K, N, dt = sc.steps, sc.n, sc.dt
    ref = sc.references()
    tr = cfg.transport
    plant = Plant(sc.params, sc.eta0, sc.sigma0, sc.disturbance, dt,
                  cfg.simulation.plant_substeps, sc.transport,
                  Link(tr.drop_probability, tr.delay_steps, tr.seed))
    obs = sc.observer
    state = obs.initial_state(plant.eta)
    hold = initial_hold(N)

    eta_log = np.full((K + 1, N, 5), np.nan)
    sigma_log = np.full((K + 1, N, 5), np.nan)
    fired = np.zeros((K, N, 5), dtype=bool)
    relative = np.zeros((K, N, 5), dtype=bool)
    sent = np.zeros((K, N), dtype=bool)
    rec = {name: np.full((K, N, 5), np.nan) for name in signals}
    eta_log[0], sigma_log[0] = plant.eta, plant.sigma
    result = SimResult(
        names=sc.names, dt=dt, t=sc.time_grid(), eta=eta_log, sigma=sigma_log, fired=fired,
        relative=relative, sent=sent, signals=rec, kappa1=sc.gains.kappa1,
        kappa2=sc.gains.kappa2, trigger=sc.trigger.mode, observer=obs.name,
        transport=sc.transport,
    )
    stop_on_violation = cfg.controller.on_violation == "stop"
    rec_items = list(rec.items())
    bar = _progress(K, progress, cfg.name)
    t_start = time.perf_counter()
    k = 0
    try:
        for k in range(K):
            eta = plant.eta
            out = obs.output(state, eta)
            cs = control_step(sc, hold, eta, ref.x0[k], ref.x0_dot[k], ref.x0_ddot[k],
                              out.state.v_hat, out.drift)
            ctl, dec = cs.control, cs.decision
            sources = {"x_hat": out.state, "v_hat": out.state, "d_hat": out.state,
                       "x_tilde": out, "e1": ctl, "e2": ctl, "v_d": ctl, "u_bar": ctl,
                       "varpi": dec, "u_eq": cs, "tau": cs} if rec_items else {}
            fired[k], relative[k], sent[k] = dec.fired, dec.relative, cs.send
            for name, arr in rec_items:
                arr[k] = getattr(sources[name], name)
            if ctl.violated1.any() or ctl.violated2.any():
                result.violations.extend(
                    _violations(sc, k, ctl.e1, ctl.e2, ctl.violated1, ctl.violated2))
                if stop_on_violation:
                    result.stop_reason = result.violations[0].describe()
                    break
            state = obs.advance(out, cs.applied, dt)
            hold = cs.state
            _deliver(plant, cs)
            plant.step()
            eta_log[k + 1], sigma_log[k + 1] = plant.eta, plant.sigma
            if bar is not None and k % 1000 == 999:
                bar.update(1000)
        else:
            k = K
    except SingularAttitudeError as exc:
        result.stop_reason = f"step {k}: {exc}"
    finally:
        if bar is not None:
            bar.close()
    result.steps_done = k
    result.wall_s = time.perf_counter() - t_start
    return result


def _deliver(plant: Plant, cs) -> None:
    """Hand what the controllers sent at this step to the plant (through its link)."""
    if plant.transport == "wrench":
        if cs.send.any():
            plant.offer_wrenches(cs.send, cs.tau)
    else:
        plant.offer_channels(cs.decision.fired, cs.applied)


def simulate_batch(
    configs: list[ScenarioConfig],
    progress: bool | None = None,
    signals: tuple[str, ...] = ("e1", "e2"),
) -> tuple[SimResult, list[slice]]:
    """Run many scenarios at once as the rows of one vectorised run (sweeps, Monte Carlo).

    The scenarios may differ in trigger (mode and constants), gains, bounds, offsets and
    initial state, and must share the rest (:data:`~auv_formation.scenario.SHARED_SECTIONS`).
    Returns the joint result and the row slice of each scenario; a barrier crossing stops
    the whole batch only if ``controller.on_violation`` is ``stop``.
    """
    from auv_formation.scenario import stack_scenarios

    stacked, slices = stack_scenarios([build_scenario(c) for c in configs])
    return simulate(stacked, progress=progress, signals=signals), slices
