"""Oracles several test files share: what a run must equal.

- :func:`node_path`: the run as the ROS graph computes it (per-follower steppers, then the
  plant), with no compiled loop: the engine must equal it.
- :func:`assert_same_as_engine`: a lockstep ROS run's bag holds the engine's numbers.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from auv_formation.engine import simulate
from auv_formation.event_controller import control_step, initial_hold
from auv_formation.recording import read_run
from auv_formation.scenario import build_scenario
from auv_formation.stepper import ControllerStepper, ObserverStepper
from plant_sim.link import Link
from plant_sim.model import SingularAttitudeError
from plant_sim.plant import Plant
from plant_sim.thrusters import P_APPLIED

__all__ = ["assert_same_as_engine", "node_path"]


def node_path(cfg, steppers: bool = True) -> dict[str, np.ndarray]:
    """The run as the graph computes it: per follower an observer and a controller called once
    per step, then the plant (with its thrusters, if the scenario has them), with no compiled
    loop. ``steppers``: the per-follower objects the nodes use (auv_formation.stepper);
    otherwise the array wrappers (all rows at once).

    Returns ``eta`` (steps + 1, N, 5), per step ``fired`` (N, 5), ``sent`` (N,: a message
    went out), ``u_eq`` (N, 5: the input the observer integrates, m/s^2, rad/s^2) and, with
    thrusters, ``thrust_applied`` (N, 5: the body wrench the plant applied over the step,
    N, N m; zeros without), and the plant's ``delivered`` and ``dropped`` counters."""
    sc = build_scenario(cfg)
    tr = cfg.transport
    plant = Plant(sc.params, sc.eta0, sc.sigma0, sc.disturbance, sc.dt,
                  cfg.simulation.plant_substeps, sc.transport,
                  Link(tr.drop_probability, tr.delay_steps, tr.seed),
                  noise_std=sc.noise_std, noise_seed=sc.noise_seed,
                  thrusters=sc.thruster_rows())
    obs, hold, ref = sc.observer, initial_hold(sc.n), sc.references()
    state = obs.initial_state(plant.measured())
    ostep = [ObserverStepper(sc.rows(i)) for i in range(sc.n)]
    cstep = [ControllerStepper(sc.rows(i)) for i in range(sc.n)]
    etas, fired, u_eq, sent, thrust = [plant.eta.copy()], [], [], [], []
    for k in range(sc.steps):
        x = plant.measured().copy()
        if steppers:
            for i in range(sc.n):
                ostep[i].output(x[i])
                pose = ostep[i].x_hat if cfg.controller.pose == "estimate" else x[i]
                cstep[i].step(k, pose, ref.x0[k], ref.x0_dot[k], ref.x0_ddot[k],
                              ostep[i].v_hat, ostep[i].drift)
            f = np.array([c.fired for c in cstep])
            applied = np.array([c.applied for c in cstep])
            tau = np.array([c.tau for c in cstep])
            send = f.any(axis=1)
            violated = any(c.violated for c in cstep)
        else:
            out = obs.output(state, x)
            pose = out.state.x_hat if cfg.controller.pose == "estimate" else x
            cs = control_step(sc, hold, pose, ref.x0[k], ref.x0_dot[k], ref.x0_ddot[k],
                              out.state.v_hat, out.drift)
            f, applied, tau, send = cs.decision.fired, cs.applied, cs.tau, cs.send
            violated = bool(cs.control.violated1.any() or cs.control.violated2.any())
        fired.append(f.copy())
        u_eq.append(applied.copy())
        sent.append(np.asarray(send, dtype=bool).copy())
        if violated and cfg.controller.on_violation == "stop":
            break
        if steppers:
            for i in range(sc.n):
                ostep[i].advance(cstep[i].applied, sc.dt)
        else:
            state, hold = obs.advance(out, cs.applied, sc.dt), cs.state
        for i in range(sc.n):
            if sc.transport == "wrench":
                if send[i]:
                    plant.offer_wrench(i, tau[i])
            else:
                for j in np.flatnonzero(f[i]):
                    plant.offer_channel(i, int(j), float(applied[i, j]))
        try:
            plant.step()
        except SingularAttitudeError:
            break
        etas.append(plant.eta.copy())
        thrust.append(np.zeros((sc.n, 5)) if plant.thruster_state is None
                      else plant.thruster_state[:, P_APPLIED, :5].copy())
    return {"eta": np.array(etas), "fired": np.array(fired), "u_eq": np.array(u_eq),
            "sent": np.array(sent), "thrust_applied": np.array(thrust),
            "delivered": plant.delivered, "dropped": plant.dropped}


def assert_same_as_engine(bag: Path, cfg: object, steps: int) -> object:
    """The bag of a lockstep ROS run of ``steps`` steps holds the engine's numbers: the same
    events, every acknowledged, eta, x_hat, u_eq, v_hat and e1 to 1e-9, the same wrench
    steps. Returns the engine's run."""
    rr = read_run(bag)
    eng = simulate(cfg, progress=False)
    assert rr.steps == eng.steps_done == steps
    for i, f in enumerate(rr.followers):
        np.testing.assert_array_equal(f.fired, eng.fired[:, i])
        assert f.acked.all()
        np.testing.assert_allclose(f.eta, eng.eta[:steps, i], rtol=0, atol=1e-9)
        np.testing.assert_allclose(f.x_hat, eng.signals["x_hat"][:, i], rtol=0, atol=1e-9)
        np.testing.assert_allclose(f.u_eq, eng.signals["u_eq"][:, i], rtol=0, atol=1e-9)
        np.testing.assert_allclose(f.v_hat, eng.signals["v_hat"][:, i], rtol=0, atol=1e-9)
        np.testing.assert_allclose(f.e1, eng.signals["e1"][:, i], rtol=0, atol=1e-9)
        if cfg.transport.mode == "wrench":
            np.testing.assert_array_equal(f.wrench_steps, np.flatnonzero(eng.sent[:, i]))
    return eng
