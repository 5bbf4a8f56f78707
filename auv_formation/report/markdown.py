"""``report.md``: every number computed (see :mod:`auv_formation.report.numbers`), the
paper's beside ours, never in place of ours.

One file: it renders one document, a small function per section in the order the sections
appear (Table 1, tracking, inputs, margins, intervals, observer, comparison, verdicts), all
over the same :class:`~auv_formation.report.numbers.ReportNumbers` and table helpers; the
numbers themselves are computed elsewhere.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from auv_formation.outputs import write_text
from auv_formation.report.data import RunView
from auv_formation.report.numbers import ObserverStats, ReportNumbers
from auv_formation.report.style import CHANNELS
from auv_formation.triggers.registry import RELATIVE_BRANCH_MODES

__all__ = ["report_markdown"]

_U = ("m", "m", "m", "rad", "rad")


def _row(cells: list[str]) -> str:
    return "| " + " | ".join(cells) + " |"


def _table(head: list[str], rows: list[list[str]]) -> list[str]:
    return [_row(head), _row(["---"] * len(head)), *(_row(r) for r in rows)]


def _s(v: float | None, fmt: str = ".2f") -> str:
    return "never" if v is None else format(v, fmt)


def _e(v: float, fmt: str) -> str:
    """A figure, or ``n/a`` where it was not measured (NaN: a run that did not reach its
    tail)."""
    return format(v, fmt) if np.isfinite(v) else "n/a"


def _pct(v: float) -> str:
    return f"{100 * v:.1f} %" if np.isfinite(v) else "n/a"


def _table1(n: ReportNumbers) -> list[str]:
    c = n.counts
    tt = n.paper["time_triggered_updates_per_channel"]
    pf = list(n.paper["followers"].values())
    head = ["follower", "source", *CHANNELS, "wrench topic messages"]
    rows = [["all", "time-triggered (ours)", *(str(b) for b in c.followers[0].baseline_updates),
             str(c.steps)]]
    for i, f in enumerate(c.followers):
        rows.append([f.name, "ours", *(f"{u} ({r:.1f} %)" for u, r in
                                       zip(f.channel_updates, f.reduction_pct, strict=True)),
                     f"{f.bag_count} ({f.wrench_reduction_pct:.1f} %)"])
        if i < len(pf):
            rows.append([f"follower {i + 1}", "paper", *(f"{u} ({100 * (1 - u / tt):.1f} %)"
                                                        for u in pf[i]["channel_updates"]),
                         "not reported"])
    lines = [f"Updates per channel over {c.steps} steps (reduction against {c.baseline}); the "
             f"paper's rows are over {tt} steps. The wrench-topic column is the number of "
             "messages on `/<f>/wrench` in the bag: one message per step at which *any* "
             "channel fired, because a wrench carries all five channels.", ""]
    lines += _table(head, rows)
    per = [r for f in c.followers for r in f.reduction_pct]
    wr = [f.wrench_reduction_pct for f in c.followers]
    paper_red = [100 * (1 - u / tt) for p in pf for u in p["channel_updates"]]
    together = all(f.channel_updates == [f.wrench_messages] * 5 for f in c.followers)
    why = ("every channel is decided at once (one decision per wrench), so the two are the "
           "same" if together else "because the channels fire at mostly different steps"
           if max(wr) < min(per) else "the channels fire at different steps")
    lines += ["", f"Per channel we save {min(per):.1f}-{max(per):.1f} % of the updates (paper "
              f"{min(paper_red):.1f}-{max(paper_red):.1f} %). **On the wire that is "
              f"{min(wr):.1f}-{max(wr):.1f} % fewer wrench messages**, {why}; the paper "
              "reports only the per-channel number.", ""]
    for f in c.followers:
        lines.append(f"- {f.agreement_text().replace('DISAGREE', '**DISAGREE**')}.")
    part = [m for m in n.metrics if m.error_steps is not None and m.error_steps < m.steps]
    if part:
        lines.append("- note: the controllers decided (acknowledged) only "
                     + ", ".join(f"{m.name} {m.error_steps} of {m.steps}" for m in part)
                     + " steps (free-running); a step without a decision sent nothing, so the "
                     "reductions above count it as saved.")
    lines += [f"- note: {n}" for n in c.notes]
    lines += [f"- problem: {p}" for p in c.problems]
    return lines


def _tracking(view: RunView, n: ReportNumbers) -> list[str]:
    head = ["follower", "quantity", *(f"{ch} ({u})" for ch, u in zip(CHANNELS, _U,
                                                                     strict=True))]
    rows = []
    for m, e in zip(n.metrics, n.extras, strict=True):
        rows.append([m.name, "tail RMS e1", *(_e(v, ".2e") for v in m.tail_rms_e1)])
        rows.append(["", "tail max abs e1", *(_e(v, ".2e") for v in e.tail_max_abs_e1)])
        rows.append(["", "1 % band (0.01 κ1)", *(_e(v, ".3g") for v in e.band_e1)])
        rows.append(["", "tail time in band", *(_pct(v)
                                                for v in e.tail_fraction_in_band)])
        rows.append(["", "tail RMS e2 (m/s, rad/s)", *(_e(v, ".2e") for v in e.tail_rms_e2)])
    return [*_known_note(n), f"Over the tail t ≥ {n.tail_start_s:.0f} s (the last "
            f"{100 * view.config.metrics.tail_fraction:.0f} % of the run). The paper's "
            "\"within a 1 % error margin\" is read as |e1| ≤ 1 % of κ1 [choice: the paper does "
            "not say 1 % of what]; the tail maximum is given in absolute units too.", "",
            *_table(head, rows)]


def _known_note(n: ReportNumbers) -> list[str]:
    """Where some steps' errors are unknown (free-running: no acknowledgement), say over how
    many steps the error figures are taken."""
    part = [m for m in n.metrics if m.error_steps is not None and m.error_steps < m.steps]
    if not part:
        return []
    return ["The error figures of this section and the next are taken over the steps whose "
            "errors were recorded (acknowledged by the controller): "
            + ", ".join(f"{m.name} {m.error_steps} of {m.steps}" for m in part)
            + "; an unacknowledged step's error is unknown, not a violation.", ""]


def _inputs(n: ReportNumbers, mode: str) -> list[str]:
    head = ["follower", "quantity (tail)", *CHANNELS]
    rows = []
    for m, e in zip(n.metrics, n.extras, strict=True):
        rows.append([m.name, "std of ū (m/s², rad/s²)", *(_e(v, ".3g") for v in e.tail_rms_u_bar)])
        rows.append(["", "std of held u_eq", *(_e(v, ".3g") for v in e.tail_rms_u_eq)])
        rows.append(["", "dominant frequency of ū (Hz)",
                     *(_e(v, ".2f") for v in e.u_bar_peak_hz)])
    ratios = [a / b if b else np.inf for e in n.extras
              for a, b in zip(e.tail_rms_u_bar, e.tail_rms_u_eq, strict=True)]
    head_text = ("The continuous law ū (23) contains the observer's drift −(v̂̇ − u_eq), so it "
                 "carries the observer's steady-state oscillation; ")
    if not np.all(~np.isnan(ratios)):
        text = "the run has no tail figures (it did not reach its horizon)."
    else:
        span = f"std ū / std u_eq {min(ratios):.3g}-{max(ratios):.3g} over the channels"
        if min(ratios) > 2 and mode in RELATIVE_BRANCH_MODES:
            text = ("the held input does not follow it, because in the relative branch a "
                    f"firing channel takes ϖ (21), not ū ({span}).")
        elif min(ratios) > 2:
            text = f"the held input does not follow it ({span})."
        else:
            text = f"the held input follows it in some channels ({span})."
    return [head_text + text + " See Figs. 12-16.", "", *_table(head, rows)]


def _margins(n: ReportNumbers) -> list[str]:
    head = ["follower", "quantity", *CHANNELS]
    rows = []
    for m in n.metrics:
        rows.append([m.name, "min κ1 − abs(e1) (m, rad)", *(_e(v, ".4f") for v in m.min_margin_e1)])
        rows.append(["", "max abs(e1)/κ1", *(_e(v, ".3f") for v in m.max_abs_e1_over_kappa)])
        rows.append(["", "min κ2 − abs(e2) (m/s, rad/s)",
                     *(_e(v, ".4f") for v in m.min_margin_e2)])
        rows.append(["", "max abs(e2)/κ2", *(_e(v, ".3f") for v in m.max_abs_e2_over_kappa)])
    viol = ", ".join(f"{m.name} {m.constraint_violations}" for m in n.metrics)
    return [*_table(head, rows), "", f"Constraint violations ((step, channel) pairs with "
            f"|e| ≥ κ, e1 and e2): {viol}."]


def _intervals(view: RunView, n: ReportNumbers) -> list[str]:
    head = ["follower", "quantity", *CHANNELS]
    rows = []
    for m, e in zip(n.metrics, n.extras, strict=True):
        rows.append([m.name, "events", *(str(v) for v in e.events)])
        rows.append(["", "min interval (s)", *(_s(v, ".3g") for v in m.min_inter_event_s)])
        rows.append(["", "median interval (s)",
                     *(_s(v, ".3g") for v in m.median_inter_event_s)])
        rows.append(["", "intervals of one step", *(_pct(v)
                                                    for v in e.share_of_dt_intervals)])
    mins = [v for m in n.metrics for v in m.min_inter_event_s if v is not None]
    lo = min(mins) if mins else None
    return [f"In discrete time the smallest possible interval is one step, dt = "
            f"{view.dt:g} s, so \"no Zeno behaviour\" holds trivially; the meaningful numbers "
            "are how often the trigger fires on consecutive steps and the median. Smallest "
            f"interval measured: {_s(lo, '.3g')} s.", "", *_table(head, rows)]


def _observer(view: RunView, n: ReportNumbers) -> list[str]:
    m_cfg = view.config.metrics
    t1 = n.t1
    head = ["follower", "quantity", *CHANNELS]
    rows = []
    for m in n.metrics:
        rows.append([m.name, f"settling x − x̂ < {m_cfg.observer_band_x:g} (s)",
                     *(_s(v) for v in m.observer_settling_x_s)])
        rows.append(["", f"settling v − v̂ < {m_cfg.observer_band_v:g} (s)",
                     *(_s(v) for v in m.observer_settling_v_s)])
        rows.append(["", "tail RMS v − v̂ (m/s, rad/s)",
                     *(_e(v, ".2e") for v in m.observer_tail_rms_v)])
    for m, e in zip(n.metrics, n.extras, strict=True):
        rows.append([m.name, "tail max abs(x − x̂) (m, rad)",
                     *(_e(v, ".2e") for v in e.tail_max_abs_x_err)])
    o = view.config.observer
    settle = [v for m in n.metrics for v in m.observer_settling_x_s + m.observer_settling_v_s]
    if not all(m.completed for m in n.metrics):
        seen = "the run did not reach its horizon, so no settling time is measured"
    elif all(v == 0.0 for v in settle):
        seen = "here the closed-loop errors never leave the bands"
    elif any(v is None for v in settle):
        seen = "here some closed-loop errors do not stay inside the bands by the end of the run"
    else:
        seen = (f"here the closed-loop errors stay inside the bands after at most "
                f"{max(v for v in settle if v is not None):.2f} s")
    lines = [f"Observer in this bag: `{o.kind}`. Settling time: the first time after which the "
             "error stays inside the band (`metrics.settling_time`, bands from the config's "
             "`metrics` section). The observer starts on the measured pose with v̂(0) = 0 "
             "(docs/equations.md §7), so x − x̂ starts at zero and v − v̂ at the initial "
             f"velocity; {seen}. The replay below measures convergence from a real initial "
             "error.", "", *_table(head, rows), ""]
    lines += [
        f"Theorem 1's bound (`auv_formation/theory.py`), Q1 = Q2 = {t1.q_scale:g}·I, "
        f"ω = λmin(Ξ2) = {t1.omega:.4g} (the largest ω allowed), ϑ = 1 − ā = {t1.theta:.3g}, "
        f"σ = b̄ − 1 = {t1.sigma:.3g}; λ(Ξ1) ∈ [{t1.eig_xi1[0]:.4g}, {t1.eig_xi1[1]:.4g}], "
        f"λ(Ξ2) ∈ [{t1.eig_xi2[0]:.4g}, {t1.eig_xi2[1]:.4g}] for the gains μ = {o.mu}, "
        f"ϵ = {o.eps}:", "",
        f"- as printed, χ = λmin(Q)/λmin(Ξ): **T1 ≤ {t1.printed_s:.3g} s**;",
        f"- with χ = λmin(Q)/λmax(Ξ), the constant the Lyapunov argument supports "
        f"(ξᵀQξ ≥ λmin(Q)/λmax(Ξ)·V): **T1 ≤ {t1.derivation_s:.3g} s**.", "",
        "The printed formula lost its fraction bars and minus signs; the reading above is "
        "the only one with consistent dimensions, but the λmin in χ is probably a typo. The "
        "bound depends on the (unstated) scale of Q and on ω, holds for the continuous-time "
        "error system (exact convergence), and does not account for the explicit-Euler "
        "discretisation, whose γ·sgn term leaves a residual of order γ·dt; the measured "
        "settling times are to the bands above, not to zero.",
    ]
    lines += ["", "### Convergence from an initial error (replay)", ""]
    rp = n.replay
    if rp.impossible:
        return [*lines, f"Not replayed: {rp.impossible}. Without the input the observer "
                "integrated, a replay would only integrate NaN (`report/replay.py`)."]
    lines += ["Each observer is run open loop on the bag's recorded pose and applied input "
              "(what it saw in the run) from x̂(0) = x(0) + s in every channel, v̂(0) = v(0), "
              "d̂(0) = 0, and scored against the recorded truth (`report/replay.py`, "
              "`observers_replay.png`). Worst follower and channel, settling to the same "
              f"bands within the replay's {_horizon(n):.0f} s (\"never\": not within it):", ""]
    lines += [f"- {note}." for note in rp.inputs.notes]
    if rp.inputs.notes:
        lines.append("")
    sizes = sorted({r.size for r in rp.results})
    kinds = list(dict.fromkeys(r.observer for r in rp.results))
    head = ["observer", "settles", *(f"s = {z:g}" for z in sizes)]
    rows = []
    for k in kinds:
        for attr, what in (("settle_x_s", "x (s)"), ("settle_v_s", "v (s)")):
            cells = []
            for z in sizes:
                r = next(r for r in rp.results if r.observer == k and r.size == z)
                cells.append("diverged" if r.diverged else _s(getattr(r, attr)))
            rows.append([k, what, *cells])
    lines += _table(head, rows)
    rs = [r for r in rp.results if r.observer == "rsdaso"]
    if rs:
        lines += ["", _t1_sentence(rs, t1, _horizon(n))]
    return lines


def _horizon(n: ReportNumbers) -> float:
    """Length of the replay (s): its last sample time plus one step."""
    r = n.replay.results[0]
    return float(r.t[-1] + (r.t[1] - r.t[0] if r.t.size > 1 else 0.0))


def _t1_sentence(rs: list, t1, horizon: float) -> str:
    """RSDASO's measured settling against Theorem 1's bounds, only what the replay shows."""
    lost = [r.size for r in rs if r.diverged or r.settle_v_s is None]
    if lost:
        sizes = ", ".join(f"{z:g}" for z in lost)
        beyond = [b for b in (t1.printed_s, t1.derivation_s) if horizon > b]
        verdict = ("longer than both bounds" if len(beyond) == 2 else
                   "longer than the printed bound; the replay is too short to compare with "
                   "the λmax reading" if beyond else
                   "the replay is too short to compare with either bound")
        return (f"From s = {sizes}, RSDASO's v̂ does not settle within the replay's "
                f"{horizon:.0f} s (T1 ≤ {t1.printed_s:.3g} s as printed, ≤ "
                f"{t1.derivation_s:.3g} s in the λmax reading): {verdict}.")
    worst = max(r.settle_v_s for r in rs)
    return (f"RSDASO's slowest measured settling is {worst:.2f} s, against T1 ≤ "
            f"{t1.printed_s:.3g} s as printed and ≤ {t1.derivation_s:.3g} s in the λmax "
            "reading: the measurement "
            + ("respects" if worst <= t1.derivation_s else "exceeds")
            + " the λmax reading and "
            + ("respects" if worst <= t1.printed_s else "exceeds")
            + " the printed bound.")


def _max(values: list[float | None]) -> float | None:
    return None if any(v is None for v in values) else max(values)  # type: ignore[type-var]


def _comparison(n: ReportNumbers, source: str) -> list[str]:
    head = ["observer", "follower", "settle x (s)", "settle v (s)", "e1 into 1 % band (s)",
            "tail RMS v − v̂ x,y,z (m/s)", "tail RMS d̂ chatter x,y,z (m/s²)",
            "tail RMS e1 x,y,z (m)", "wrench msgs"]
    rows = []
    for s in n.observer_stats:
        rows.append([s.observer, s.follower, _s(_max(s.settle_x_s)), _s(_max(s.settle_v_s)),
                     _s(_max(s.settle_e1_s)),
                     ", ".join(_e(v, ".2g") for v in s.tail_rms_v_err[:3]),
                     ", ".join(_e(v, ".2g") for v in s.tail_rms_d_chatter[:3]),
                     ", ".join(_e(v, ".2g") for v in s.tail_rms_e1[:3]), str(s.wrench_messages)])
    lines = [source, "", "Settling columns give the worst channel; \"d̂ chatter\" is the RMS of "
             "d̂ minus its 1-s moving average over the tail.", "", *_table(head, rows)]
    if n.engine_vs_bag_max_abs_e1 is not None:
        lines += ["", "Check: the engine run with the bag's own observer reproduces the bag's "
                  f"e1 to max |Δe1| = {n.engine_vs_bag_max_abs_e1:.2g}."]
    return lines


def _mean_v(stats: list[ObserverStats], kind: str) -> float:
    return float(np.mean([v for s in stats if s.observer == kind for v in s.tail_rms_v_err[:3]]))


def _worst(stats: list[ObserverStats], kind: str, attr: str) -> float | None:
    vals = [v for s in stats if s.observer == kind for v in getattr(s, attr)[:3]]
    return _max(vals)


def _verdict(view: RunView, n: ReportNumbers) -> list[str]:
    c = n.counts
    tt = n.paper["time_triggered_updates_per_channel"]
    per = [r for f in c.followers for r in f.reduction_pct]
    paper_red = [100 * (1 - u / tt) for p in n.paper["followers"].values()
                 for u in p["channel_updates"]]
    wr = [f.wrench_reduction_pct for f in c.followers]
    viol = sum(m.constraint_violations for m in n.metrics)
    overlap = max(min(per), min(paper_red)) <= min(max(per), max(paper_red))
    ours = [u for f in c.followers for u in f.channel_updates]
    theirs = [u for p in n.paper["followers"].values() for u in p["channel_updates"]]
    counts = ("The exact counts differ, as expected: the leader path, offsets, initial "
              "state, s1, s2 and χ are not published." if ours != theirs else
              "The exact counts equal the paper's.")
    wire = (f"What the paper does not say is that one wrench topic then carries only "
            f"{min(wr):.1f}-{max(wr):.1f} % fewer messages than time-triggered control."
            if max(wr) < min(per) else
            f"One wrench topic carries {min(wr):.1f}-{max(wr):.1f} % fewer messages than "
            "time-triggered control.")
    partial = any(m.error_steps is not None and m.error_steps < m.steps for m in n.metrics)
    barrier = ("**the barrier was crossed**" if viol else
               "the barrier held at every acknowledged step" if partial else "the barrier held")
    parts = [
        f"**Communication.** Per channel our run saves {min(per):.1f}-{max(per):.1f} % of the "
        f"updates, the paper {min(paper_red):.1f}-{max(paper_red):.1f} %: the bands "
        f"{'overlap' if overlap else 'do not overlap'}. {counts} {wire}",
        f"**Tracking.** {viol} constraint violations ({barrier}). " + _tracking_verdict(view, n),
    ]
    if n.observer_stats:
        parts.append(_observers_verdict(n))
    return [p + "\n" for p in parts]


def _tracking_verdict(view: RunView, n: ReportNumbers) -> str:
    """The 1 % claim, judged only on a tail that was measured."""
    in_band = [v for e in n.extras for v in e.tail_fraction_in_band]
    ratios = [v / b for m, e in zip(n.metrics, n.extras, strict=True)
              for v, b in zip(m.tail_rms_e1, e.band_e1, strict=True)]
    if not (np.all(np.isfinite(in_band)) and np.all(np.isfinite(ratios))):
        return (f"The run did not reach its horizon ({view.steps} of "
                f"{view.config.simulation.steps} steps recorded, or it stopped), so it has no "
                "steady state to judge: nothing is said about the 1 % claim.")
    lo = min(in_band)
    return (f"Over the tail the RMS of e1 is at most {max(ratios):.2f}× the 1 % band and |e1| "
            f"is inside the band {100 * lo:.1f} % of the time or more in every channel"
            + (" — the 1 % claim holds in this reading." if lo >= 0.999 else
               " — the 1 % claim holds only partly in this reading."))


def _speed_verdict(n: ReportNumbers) -> str:
    """What the replay says about the paper's claim that RSDASO settles fastest (nothing
    when it does not say)."""
    rp = n.replay
    if rp.impossible:
        return f"The replay was not made ({rp.impossible}), so it says nothing about speed. "
    big = max(r.size for r in rp.results)
    at = {r.observer: (None if r.diverged else r.settle_x_s) for r in rp.results
          if r.size == big}
    words = {k: ("diverged" if next(r for r in rp.results if r.observer == k
                                    and r.size == big).diverged
                 else f"{v:.2f} s" if v is not None else "never") for k, v in at.items()}
    listed = ", ".join(f"{k} {w}" for k, w in words.items())
    settled = {k: v for k, v in at.items() if v is not None}
    head = f"From an initial error of {big:g} m (replay), x̂ settles in: {listed}"
    if not settled:
        return (f"{head}. No observer settles within the replay's {_horizon(n):.0f} s, so "
                "the replay cannot say which is fastest. ")
    best = min(settled.values())
    fastest = [k for k, v in settled.items() if v == best]
    if len(fastest) > 1:
        return f"{head}: {' and '.join(fastest)} settle together (no observer is fastest). "
    k = fastest[0]
    return (f"{head}: {k} is fastest"
            + (", as the paper says. " if k == "rsdaso" else ", unlike the paper's claim. "))


def _observers_verdict(n: ReportNumbers) -> str:
    """The observers paragraph: every comparison computed, none stated without its data."""
    kinds = list(dict.fromkeys(s.observer for s in n.observer_stats))
    chat = {k: _mean_v(n.observer_stats, k) for k in kinds}
    e1 = {k: float(np.mean([v for s in n.observer_stats if s.observer == k
                            for v in s.tail_rms_e1[:3]])) for k in kinds}
    text = f"**Observers.** {_speed_verdict(n)}"
    known = [k for k in kinds if np.isfinite(chat[k])]
    if not known:
        return text + ("The closed-loop runs give no tail figures (none reached its tail), so "
                       "nothing is said about fluctuation or tracking.")
    calm = min(known, key=lambda k: chat[k])
    text += ("In closed loop the mean tail RMS of v − v̂ (x, y, z) is "
             + ", ".join(f"{k} {chat[k]:.3g} m/s" if np.isfinite(chat[k]) else f"{k} n/a"
                         for k in kinds)
             + f": {calm} fluctuates least"
             + (", so the paper's claim that RSDASO fluctuates less is **not** reproduced: "
                "its γ·sgn term, integrated by explicit Euler at dt, sustains a limit cycle "
                "(Figs. 17-24, observers_chatter_*.png)" if calm != "rsdaso" else
                ", in line with the paper") + ". ")
    track = [k for k in kinds if np.isfinite(e1[k])]
    listed = ", ".join(f"{k} {e1[k]:.2g} m" for k in track)
    if "rsdaso" in track and len(track) > 1:
        best = min(track, key=lambda k: e1[k])
        text += ("The tracking error itself is " + ("smallest" if best == "rsdaso" else
                                                    "not smallest")
                 + f" with RSDASO (mean tail RMS e1 x, y, z: {listed}).")
    elif track:
        text += f"Mean tail RMS e1 x, y, z: {listed}."
    return text


def report_markdown(view: RunView, n: ReportNumbers, figures: list[tuple[str, Path]],
                    out: Path, source: str, all_figures: bool = True) -> Path:
    """Write ``out/report.md`` and return its path (``all_figures``: every figure was drawn;
    otherwise the list says how to draw the others)."""
    cfg = view.config
    run = view.run.run or {}
    lines = [f"# Report: {cfg.name} ({view.run.path})", "",
             f"Read from the bag `{view.run.path}` with `auv_formation.recording.read_run`: "
             f"{view.steps} steps of dt = {view.dt:g} s, {len(view.followers)} followers, "
             f"trigger `{cfg.trigger.mode}` (s1 = {cfg.trigger.s1}, s2 = {cfg.trigger.s2}, "
             f"χ = {cfg.trigger.chi}, ℓ = {cfg.trigger.ell}), observer `{cfg.observer.kind}`, "
             f"transport `{cfg.transport.mode}`. Run record: completed "
             f"{run.get('ok', 'unknown')}, {run.get('steps_done', '?')} steps, wall "
             f"{run.get('wall_s', float('nan')):.1f} s.", "", "## Figures", ""]
    lines += [f"- [{title}]({p.name})" for title, p in figures]
    if not all_figures:
        lines += ["", "These are the headline figures; `auv-formation report --all` also draws "
                  "the velocities (Figs. 7-11), the wrench, the observer's errors and estimates "
                  "(Figs. 17-24), its replay, Figs. 31-33, the fluctuation per follower and the "
                  "GIF. The numbers below are the same either way."]
    lines += ["", "## Table 1: updates per channel and wrench messages", "", *_table1(n)]
    lines += ["", "## Tracking error in steady state (Figs. 2-6)", "", *_tracking(view, n)]
    lines += ["", "## Inputs in steady state (Figs. 12-16)", "", *_inputs(n, cfg.trigger.mode)]
    lines += ["", "## Constraint margins", "", *_margins(n)]
    lines += ["", "## Inter-event intervals (Figs. 25-29)", "", *_intervals(view, n)]
    lines += ["", "## Observer settling against Theorem 1", "", *_observer(view, n)]
    if n.observer_stats:
        lines += ["", "## RSDASO against FTDO and FDO (Figs. 31-33)", "",
                  *_comparison(n, source)]
    lines += ["", "## Where we agree with the paper and where we do not", "",
              *_verdict(view, n)]
    path = out / "report.md"
    write_text(path, "\n".join(lines).rstrip() + "\n")
    return path
