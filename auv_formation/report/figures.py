"""The paper's tracking figures from a recorded run: trajectories (Fig. 1), pose errors
(Figs. 2-6), velocities (Figs. 7-11), control inputs (Figs. 12-16) and the held wrench.

Each function draws one PNG and returns its path. Arrays come from a :class:`RunView`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from auv_formation.report.data import RunView
from auv_formation.report.style import (
    CHANNELS,
    FOLLOWER_COLOURS,
    label,
    legend_outside,
    new_figure,
    save,
    time_window,
)

__all__ = ["envelope", "fig_errors", "fig_inputs", "fig_trajectories", "fig_velocities",
           "fig_wrench", "steady_window", "transient_window"]


def transient_window(view: RunView, length: float = 20.0) -> tuple[float, float]:
    """The first ``length`` seconds (or the whole run if shorter)."""
    return 0.0, min(length, float(view.t[-1]) + view.dt)


def steady_window(view: RunView, length: float = 3.0) -> tuple[float, float]:
    """A ``length``-second window starting half-way through the run."""
    end = float(view.t[-1]) + view.dt
    length = min(length, end)
    start = min(0.5 * end, end - length)
    return start, start + length


def fig_trajectories(view: RunView, path: Path) -> Path:
    """Fig. 1: the leader's reference x0, each follower's desired path x0 - P_i and true path,
    in 3-D (NED, depth down) and in a top view, plus a top view of the first seconds."""
    fig = Figure(figsize=(15, 5.6), layout="constrained")
    grid = fig.add_gridspec(1, 3, width_ratios=(1.3, 1, 1))
    ax3 = fig.add_subplot(grid[0, 0], projection="3d")
    top = fig.add_subplot(grid[0, 1])
    zoom = fig.add_subplot(grid[0, 2])
    x0 = view.x0
    ax3.plot(x0[:, 0], x0[:, 1], x0[:, 2], color="k", lw=1.2, label="leader reference $x_0$")
    top.plot(x0[:, 1], x0[:, 0], color="k", lw=1.2, label="leader reference $x_0$")
    w = time_window(view.t, *transient_window(view, 25.0))
    zoom.plot(x0[w, 1], x0[w, 0], color="k", lw=1.2)
    for i, f in enumerate(view.followers):
        c = FOLLOWER_COLOURS[i % len(FOLLOWER_COLOURS)]
        des = x0 - view.offsets[i]
        eta = f.eta
        ax3.plot(des[:, 0], des[:, 1], des[:, 2], color=c, lw=1.0, ls="--",
                 label=f"{f.name} desired $x_0 - P_i$")
        ax3.plot(eta[:, 0], eta[:, 1], eta[:, 2], color=c, lw=1.4, alpha=0.8,
                 label=f"{f.name} true path")
        ax3.scatter(*eta[0, :3], color=c, marker="o", s=25)
        top.plot(des[:, 1], des[:, 0], color=c, lw=1.0, ls="--")
        top.plot(eta[:, 1], eta[:, 0], color=c, lw=1.4, alpha=0.8)
        zoom.plot(des[w, 1], des[w, 0], color=c, lw=1.0, ls="--")
        zoom.plot(eta[w, 1], eta[w, 0], color=c, lw=1.4, alpha=0.8)
        zoom.scatter(eta[0, 1], eta[0, 0], color=c, marker="o", s=25, zorder=3)
    ax3.set_xlabel("north x (m)")
    ax3.set_ylabel("east y (m)")
    ax3.set_zlabel("depth z (m, down)")
    ax3.invert_zaxis()
    ax3.set_title("3-D paths (Fig. 1)")
    for ax, title in ((top, "top view, whole run"),
                      (zoom, f"top view, first {view.t[w][-1] + view.dt:.0f} s (start: dots)")):
        ax.set_xlabel("east y (m)")
        ax.set_ylabel("north x (m)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(title)
        ax.grid(alpha=0.3)
    handles, labels = ax3.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=5, fontsize=9, frameon=False)
    fig.suptitle("Fig. 1: leader reference, desired and true follower paths (NED frame)")
    return save(fig, path)


def fig_errors(view: RunView, path: Path) -> Path:
    """Figs. 2-6: e1 per channel; left the first 5 s with the +-kappa1 bounds, right the rest
    of the run with the 1 % band (0.01 kappa1) and the start of the tail used for the RMS."""
    fig, axes = new_figure(5, 2, 14, 13)
    K = view.steps
    t = view.t
    t_tail = float(t[int(np.floor(K * (1.0 - view.config.metrics.tail_fraction)))])
    lo, hi = transient_window(view, 5.0)
    first = time_window(t, lo, hi)
    rest = time_window(t, hi, float(t[-1]) + view.dt) if hi < t[-1] else slice(None)
    for j in range(5):
        full, zoom = axes[j]
        for i, f in enumerate(view.followers):
            c = FOLLOWER_COLOURS[i % len(FOLLOWER_COLOURS)]
            k1, band = view.kappa1[i, j], 0.01 * view.kappa1[i, j]
            full.plot(t[first], f.e1[first, j], color=c, lw=1.2, label=f"{f.name} $e_1$")
            full.axhline(k1, color=c, ls="--", lw=0.9, label=f"{f.name} ±κ1 = ±{k1:g}")
            full.axhline(-k1, color=c, ls="--", lw=0.9)
            zoom.plot(t[rest], f.e1[rest, j], color=c, lw=0.8, label=f"{f.name} $e_1$")
            zoom.axhline(band, color=c, ls=":", lw=1.2, label=f"{f.name} ±1 % κ1 = ±{band:g}")
            zoom.axhline(-band, color=c, ls=":", lw=1.2)
        zoom.axvline(t_tail, color="0.4", lw=0.8, ls="-.", label="tail start (RMS window)")
        full.set_ylabel(label("$e_1$", j))
        zoom.set_ylabel(label("$e_1$", j))
        full.set_title(f"Fig. {2 + j}: $e_1$ {CHANNELS[j]}, first {hi:.0f} s, bounds ±κ1")
        zoom.set_title(f"Fig. {2 + j}: $e_1$ {CHANNELS[j]}, t ≥ {t[rest][0]:.0f} s, with the "
                       "1 % band")
        full.grid(alpha=0.3)
        zoom.grid(alpha=0.3)
        if j == 0:
            full.legend(fontsize=8, loc="upper right", ncol=2)
            zoom.legend(fontsize=8, loc="upper right", ncol=3)
    for ax in axes[-1]:
        ax.set_xlabel("time t (s)")
    fig.suptitle("Figs. 2-6: pose tracking errors $e_1 = x_i - x_0 + P_i$ and the constraint "
                 "|e1| < κ1")
    return save(fig, path)


def fig_velocities(view: RunView, path: Path) -> Path:
    """Figs. 7-11: true earth-frame velocity v = eta_dot against the virtual law v_d (19),
    whole run (left) and the first 20 s (right)."""
    fig, axes = new_figure(5, 2, 14, 13)
    t = view.t
    w = time_window(t, *transient_window(view))
    for j in range(5):
        for ax, s in zip(axes[j], (slice(None), w), strict=True):
            for i, f in enumerate(view.followers):
                c = FOLLOWER_COLOURS[i % len(FOLLOWER_COLOURS)]
                ax.plot(t[s], f.eta_dot[s, j], color=c, lw=1.2, label=f"{f.name} true v")
                ax.plot(t[s], f.v_d[s, j], color="k" if i == 0 else "0.45", lw=0.9, ls="--",
                        label=f"{f.name} desired $v_d$")
            ax.set_ylabel(label("v", j, 1))
            ax.grid(alpha=0.3)
        axes[j, 0].set_title(f"Fig. {7 + j}: velocity {CHANNELS[j]}, whole run")
        axes[j, 1].set_title(f"Fig. {7 + j}: velocity {CHANNELS[j]}, first "
                             f"{t[w][-1] + view.dt:.0f} s")
    for ax in axes[-1]:
        ax.set_xlabel("time t (s)")
    legend_outside(fig, axes[0, 0])
    fig.suptitle("Figs. 7-11: true earth-frame velocity $v = R(\\eta)\\sigma$ against the "
                 "virtual law $v_d$ (19)")
    return save(fig, path)


def envelope(t: np.ndarray, y: np.ndarray, window: float) -> tuple[np.ndarray, ...]:
    """Block mean, min and max of ``y`` over consecutive ``window``-second blocks, at the
    block centres: a readable whole-run view of a signal that chatters step to step."""
    dt = float(t[1] - t[0]) if t.size > 1 else 1.0
    n = max(1, round(window / dt))
    m = (y.size // n) * n
    if m == 0:
        return t, y, y, y
    blocks = y[:m].reshape(-1, n)
    centres = t[:m].reshape(-1, n).mean(axis=1)
    return centres, blocks.mean(axis=1), blocks.min(axis=1), blocks.max(axis=1)


def _hold_panel(ax, view: RunView, i: int, j: int, w: slice, law: str) -> None:
    f = view.followers[i]
    t = view.t
    c = FOLLOWER_COLOURS[i % len(FOLLOWER_COLOURS)]
    if law == "u_bar":
        ax.plot(t[w], f.u_bar[w, j], color="0.35", lw=0.9, label="continuous law ū (23)")
    else:
        ax.plot(t[w], f.varpi[w, j], color="k", lw=0.8, drawstyle="steps-post",
                label="trigger candidate ϖ (21)")
    ax.plot(t[w], f.u_eq[w, j], color=c, lw=1.5, drawstyle="steps-post",
            label="held $u_{eq}$ (zero-order hold)")
    ev = np.flatnonzero(f.fired[w, j]) + w.start
    span = t[w][-1] - t[w][0] + view.dt
    ax.plot(t[ev], f.u_eq[ev, j], ls="none", marker="o", ms=3, color=c,
            label=f"events: {ev.size} in {span:.1f} s")
    ax.legend(fontsize=7, loc="best", framealpha=0.85)
    ax.grid(alpha=0.3)
    ax.set_ylabel(label("u", j, 2))


def fig_inputs(view: RunView, path: Path) -> Path:
    """Figs. 12-16: the held input u_eq. Column 1: whole run as 1-s mean and min-max band per
    follower; column 2: a 3-s zoom of follower 1 against the continuous law u_bar (23);
    columns 3-4: a 1-s zoom of each follower against the trigger's candidate varpi (21), the
    value a firing channel takes (in the relative branch varpi is not u_bar)."""
    n = len(view.followers)
    fig, axes = new_figure(5, 2 + n, 5.2 * (2 + n), 14)
    t = view.t
    wide = time_window(t, *steady_window(view, 3.0))
    narrow = time_window(t, *steady_window(view, 1.0))
    for j in range(5):
        full = axes[j, 0]
        for i, f in enumerate(view.followers):
            c = FOLLOWER_COLOURS[i % len(FOLLOWER_COLOURS)]
            tc, mean, lo, hi = envelope(t, f.u_eq[:, j], 1.0)
            full.fill_between(tc, lo, hi, color=c, alpha=0.3, lw=0,
                              label=f"{f.name} 1-s min-max")
            full.plot(tc, mean, color=c, lw=1.0, label=f"{f.name} 1-s mean")
        lo, hi = np.nanpercentile(np.concatenate([f.u_eq[:, j] for f in view.followers]),
                                  [0.5, 99.5])
        pad = 0.3 * (hi - lo) + 1e-6
        full.set_ylim(lo - pad, hi + pad)
        full.set_ylabel(label("$u_{eq}$", j, 2))
        full.set_title(f"Fig. {12 + j}: held $u_{{eq}}$ {CHANNELS[j]}, whole run "
                       "(y clipped to 0.5-99.5 %)", fontsize=10)
        full.grid(alpha=0.3)
        if j == 0:
            full.legend(fontsize=7, loc="upper right", ncol=2)
        _hold_panel(axes[j, 1], view, 0, j, wide, "u_bar")
        axes[j, 1].set_title(f"{view.names[0]}, {CHANNELS[j]}: $u_{{eq}}$ against ū",
                             fontsize=10)
        for i in range(n):
            _hold_panel(axes[j, 2 + i], view, i, j, narrow, "varpi")
            axes[j, 2 + i].set_title(f"{view.names[i]}, {CHANNELS[j]}: $u_{{eq}}$ against ϖ",
                                     fontsize=10)
    for ax in axes[-1]:
        ax.set_xlabel("time t (s)")
    fig.suptitle("Figs. 12-16: held equivalent input $u_{eq}$ (event-triggered, zero-order "
                 "hold), the continuous law ū and the trigger candidate ϖ")
    return save(fig, path)


def fig_wrench(view: RunView, path: Path) -> Path:
    """The body wrench actually sent on ``/<f>/wrench`` and held by the plant (N, N m):
    the first 5 s as sent (steps), and the rest as 1-s mean and min-max band."""
    fig, axes = new_figure(5, 2, 14, 12)
    names = ("surge X (N)", "sway Y (N)", "heave Z (N)", "pitch M (N m)", "yaw N (N m)")
    t = view.t
    lo_t, hi_t = transient_window(view, 5.0)
    first = time_window(t, lo_t, hi_t)
    rest = time_window(t, hi_t, float(t[-1]) + view.dt) if hi_t < t[-1] else slice(None)
    for j in range(5):
        a, b = axes[j]
        vals = []
        for i, f in enumerate(view.followers):
            if f.tau is None:
                continue
            c = FOLLOWER_COLOURS[i % len(FOLLOWER_COLOURS)]
            a.plot(t[first], f.tau[first, j], color=c, lw=0.8, drawstyle="steps-post",
                   label=f"{f.name} ({f.wrench_steps.size} messages in the run)")
            tc, mean, lo, hi = envelope(t[rest], f.tau[rest, j], 1.0)
            b.fill_between(tc, lo, hi, color=c, alpha=0.3, lw=0, label=f"{f.name} 1-s min-max")
            b.plot(tc, mean, color=c, lw=1.0, label=f"{f.name} 1-s mean")
            vals.append(f.tau[rest, j])
        if vals:
            lo, hi = np.nanpercentile(np.concatenate(vals), [0.5, 99.5])
            pad = 0.3 * (hi - lo) + 1e-6
            b.set_ylim(lo - pad, hi + pad)
        for ax in (a, b):
            ax.set_ylabel(names[j])
            ax.grid(alpha=0.3)
        a.set_title(f"{names[j].split()[0]}: first {hi_t:.0f} s, as sent", fontsize=10)
        b.set_title(f"{names[j].split()[0]}: t ≥ {t[rest][0]:.0f} s (y clipped to 0.5-99.5 %)",
                    fontsize=10)
        if j == 0:
            a.legend(fontsize=8, loc="upper right")
            b.legend(fontsize=8, loc="upper right", ncol=2)
    for ax in axes[-1]:
        ax.set_xlabel("time t (s)")
    fig.suptitle("Held body wrench τ as carried by the /<f>/wrench topic (zero-order hold at "
                 "the plant)")
    return save(fig, path)
