"""A 40-run screen of the realistic preset's design space (issue 21): the law's hold, the
tolerance, the low-pass, the integral rule's reference, a dwell, the drift filter
(``controller.drift_filter``) and the resend of a lost wrench (``transport.resend``, today's
preset: :data:`PRESET`), each variant a Monte
Carlo study of ``config/realistic.yaml`` with ``--set`` overrides on the same draws as the
200-run studies (seeds 0-39 of them), and each event-triggered variant judged against
time-triggered control with **its own law and low-pass** (the variant's ``baseline``) and
against the fair baseline of the issue (``research/realistic_mc/baseline/``: time-triggered,
the paper's law, no filter).

    python research/realistic_mc/screen.py run      # every variant (about 30 s each, quiet)
    python research/realistic_mc/screen.py          # the table, from screen.csv

``run`` writes each study to ``runs/realistic_screen/<name>/`` and keeps one compact row per
run in ``screen.csv`` here (the table is computed from it; tests/test_research.py checks the
table in docs/choices.md against it).
"""

from __future__ import annotations

import csv
import math
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).parent
ROOT = HERE.parent.parent
RUNS = 40
DRAWS = ["--model-error", "0.2", "--disturbance-scale", "0.0,2.0", "--velocity", "0.1,0.02",
         "--margin", "0.05"]
TIME = ["trigger.mode=time", "trigger.integral_reference=filtered"]
#: what the variants of the previous preset (the held law at tolerance 0.04, before the drift
#: filter) undo of today's config/realistic.yaml first, so that they stay what they measured
PREVIOUS = ["controller.drift_filter=0.0", "trigger.filter=0.2", "trigger.tolerance=0.04",
            "transport.resend=false"]

#: name -> (overrides of config/realistic.yaml, the time-triggered variant it is judged by)
_BEFORE: dict[str, tuple[list[str], str | None]] = {
    # time-triggered, each law and low-pass sent at every step
    "time_hold0": ([*TIME, "controller.hold=0.0"], None),
    "time_hold0.1": ([*TIME, "controller.hold=0.1"], None),
    "time_hold0.25": ([*TIME, "controller.hold=0.25"], None),
    "time_hold0.3": ([*TIME, "controller.hold=0.3"], None),
    "time_hold0.3_filter0.5": ([*TIME, "controller.hold=0.3", "trigger.filter=0.5"], None),
    # the paper's law (the previous preset) and its neighbours
    "hold0_tol0.045": (["controller.hold=0.0", "trigger.tolerance=0.045"], "time_hold0"),
    "hold0_tol0.03": (["controller.hold=0.0", "trigger.tolerance=0.03"], "time_hold0"),
    "hold0_filtered_tol0.045": (["controller.hold=0.0", "trigger.tolerance=0.045",
                                 "trigger.integral_reference=filtered"], "time_hold0"),
    "hold0_filter0.5": (["controller.hold=0.0", "trigger.tolerance=0.045",
                         "trigger.filter=0.5"], None),
    "hold0_periodic10": (["controller.hold=0.0", "trigger.mode=vector", "trigger.tolerance=1e-7",
                          "trigger.dwell_steps=9", "trigger.cap=0",
                          "trigger.integral_reference=filtered"], "time_hold0"),
    # the held law (alpha terms), raw reference
    "hold0.05_tol0.045": (["controller.hold=0.05", "trigger.tolerance=0.045"], None),
    "hold0.1_tol0.045": (["controller.hold=0.1", "trigger.tolerance=0.045"], "time_hold0.1"),
    "hold0.1_tol0.03": (["controller.hold=0.1", "trigger.tolerance=0.03"], "time_hold0.1"),
    "hold0.1_filter0.1": (["controller.hold=0.1", "trigger.filter=0.1",
                           "trigger.tolerance=0.045"], None),
    "hold0.1_filter0.3": (["controller.hold=0.1", "trigger.filter=0.3",
                           "trigger.tolerance=0.045"], None),
    "hold0.2_tol0.045": (["controller.hold=0.2", "trigger.tolerance=0.045"], None),
    "hold0.2_tol0.035": (["controller.hold=0.2", "trigger.tolerance=0.035"], None),
    "hold0.25_tol0.04": (["controller.hold=0.25", "trigger.tolerance=0.04"], "time_hold0.25"),
    "hold0.25_tol0.045": (["controller.hold=0.25", "trigger.tolerance=0.045"], "time_hold0.25"),
    "hold0.3_tol0.045": (["controller.hold=0.3", "trigger.tolerance=0.045"], "time_hold0.3"),
    "hold0.3_tol0.04": (["controller.hold=0.3", "trigger.tolerance=0.04"], "time_hold0.3"),
    "hold0.3_tol0.035": (["controller.hold=0.3", "trigger.tolerance=0.035"], "time_hold0.3"),
    "hold0.5_tol0.045": (["controller.hold=0.5", "trigger.tolerance=0.045"], None),
    "hold1_tol0.045": (["controller.hold=1.0", "trigger.tolerance=0.045"], None),
    "hold0.3_both_tol0.045": (["controller.hold=0.3", "controller.hold_terms=both",
                               "trigger.tolerance=0.045"], None),
    "hold0.3_filter0.1": (["controller.hold=0.3", "trigger.filter=0.1",
                           "trigger.tolerance=0.045"], None),
    "hold0.3_filter0.5_tol0.035": (["controller.hold=0.3", "trigger.filter=0.5",
                                    "trigger.tolerance=0.035"], "time_hold0.3_filter0.5"),
    "hold0.3_dwell7_tol0.03": (["controller.hold=0.3", "trigger.dwell_steps=7",
                                "trigger.tolerance=0.03"], "time_hold0.3"),
    "hold0.3_dwell7_tol0.025": (["controller.hold=0.3", "trigger.dwell_steps=7",
                                 "trigger.tolerance=0.025"], "time_hold0.3"),
    # the held law, filtered reference (decide on the low-pass it sends)
    "hold0.3_filtered_tol0.005": (["controller.hold=0.3", "trigger.integral_reference=filtered",
                                   "trigger.tolerance=0.005"], "time_hold0.3"),
    "hold0.3_filtered_tol0.0075": (["controller.hold=0.3",
                                    "trigger.integral_reference=filtered",
                                    "trigger.tolerance=0.0075"], "time_hold0.3"),
    "hold0.3_filtered_tol0.01": (["controller.hold=0.3", "trigger.integral_reference=filtered",
                                  "trigger.tolerance=0.01"], "time_hold0.3"),
    "hold0.3_filtered_tol0.015": (["controller.hold=0.3", "trigger.integral_reference=filtered",
                                   "trigger.tolerance=0.015"], "time_hold0.3"),
    "hold0.3_filter0.5_filtered_tol0.005": (["controller.hold=0.3", "trigger.filter=0.5",
                                             "trigger.integral_reference=filtered",
                                             "trigger.tolerance=0.005"],
                                            "time_hold0.3_filter0.5"),
    "hold0.3_filter0.5_filtered_tol0.0075": (["controller.hold=0.3", "trigger.filter=0.5",
                                              "trigger.integral_reference=filtered",
                                              "trigger.tolerance=0.0075"],
                                             "time_hold0.3_filter0.5"),
}


def _drift(tau: str, filt: str, tol: str | None) -> list[str]:
    """Overrides of the preset before the resend (the drift filter): drift time constant,
    low-pass and, for an event-triggered variant, the tolerance; no resend."""
    sets = [f"controller.drift_filter={tau}", f"trigger.filter={filt}", "transport.resend=false"]
    return [*sets, f"trigger.tolerance={tol}"] if tol else [*TIME, *sets]


#: the drift filter (the preset before the resend: drift 2 s, low-pass 0.1 s, tolerance 0.008)
_DRIFT: dict[str, tuple[list[str], str | None]] = {
    "time_drift0.5_filter0.05": (_drift("0.5", "0.05", None), None),
    "time_drift0.5_filter0.1": (_drift("0.5", "0.1", None), None),
    "time_drift1_filter0.1": (_drift("1.0", "0.1", None), None),
    "time_drift1_filter0.15": (_drift("1.0", "0.15", None), None),
    "time_drift2_filter0.08": (_drift("2.0", "0.08", None), None),
    "time_drift2_filter0.1": (_drift("2.0", "0.1", None), None),
    "time_drift4_filter0.1": (_drift("4.0", "0.1", None), None),
    "drift0.5_filter0.05_tol0.01": (_drift("0.5", "0.05", "0.01"), "time_drift0.5_filter0.05"),
    "drift0.5_filter0.1_tol0.01": (_drift("0.5", "0.1", "0.01"), "time_drift0.5_filter0.1"),
    "drift0.5_filter0.1_tol0.012": (_drift("0.5", "0.1", "0.012"), "time_drift0.5_filter0.1"),
    "drift1_filter0.1_tol0.01": (_drift("1.0", "0.1", "0.01"), "time_drift1_filter0.1"),
    "drift1_filter0.1_tol0.008": (_drift("1.0", "0.1", "0.008"), "time_drift1_filter0.1"),
    "drift1_filter0.15_tol0.008": (_drift("1.0", "0.15", "0.008"), "time_drift1_filter0.15"),
    "drift2_filter0.08_tol0.008": (_drift("2.0", "0.08", "0.008"), "time_drift2_filter0.08"),
    "drift2_filter0.1_tol0.007": (_drift("2.0", "0.1", "0.007"), "time_drift2_filter0.1"),
    "drift2_filter0.1_tol0.0075": (_drift("2.0", "0.1", "0.0075"), "time_drift2_filter0.1"),
    "drift2_filter0.1_tol0.008": (_drift("2.0", "0.1", "0.008"), "time_drift2_filter0.1"),
    "drift4_filter0.1_tol0.008": (_drift("4.0", "0.1", "0.008"), "time_drift4_filter0.1"),
}
#: the resend (config/realistic.yaml today: ``transport.resend: true``, drift 2 s, low-pass
#: 0.1 s, tolerance 0.009), along the tolerance; time-triggered control has nothing to resend,
#: so its twin is the drift filter's
_RESEND: dict[str, tuple[list[str], str | None]] = {
    f"resend_tol{tol}": (["controller.drift_filter=2.0", "trigger.filter=0.1",
                          f"trigger.tolerance={tol}"], "time_drift2_filter0.1")
    for tol in ("0.008", "0.0085", "0.009")}
#: every variant: the earlier presets' neighbours (PREVIOUS first), the drift filter's, the
#: resend's
VARIANTS: dict[str, tuple[list[str], str | None]] = {
    **{n: ([*PREVIOUS, *sets], own) for n, (sets, own) in _BEFORE.items()}, **_DRIFT,
    **_RESEND}
#: the variant that is config/realistic.yaml as it is (the first 40 seeds of its 200-run study)
PRESET = "resend_tol0.009"
FIELDS = ["variant", "seed", "completed", "crossed", "steps_done", "wrench_max",
          "true_tail", "saturated"]


def run(names: list[str]) -> None:
    """Run the named variants' studies (all when none) and rewrite screen.csv's rows for
    them."""
    rows = _read() if (HERE / "screen.csv").exists() else []
    for name in names or list(VARIANTS):
        out = ROOT / "runs" / "realistic_screen" / name
        sets = [a for s in VARIANTS[name][0] for a in ("--set", s)]
        subprocess.run([sys.executable, "-m", "auv_formation.cli", "montecarlo",
                        str(ROOT / "config" / "realistic.yaml"), "--runs", str(RUNS), *DRAWS,
                        "--jobs", "2", "--no-progress", "--out", str(out), *sets], check=True)
        with open(out / "montecarlo.csv", newline="") as fh:
            study = list(csv.DictReader(fh))
        rows = [r for r in rows if r["variant"] != name] + [_compact(name, r) for r in study]
    with open(HERE / "screen.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, FIELDS, lineterminator="\n")
        w.writeheader()
        w.writerows(sorted(rows, key=lambda r: (list(VARIANTS).index(r["variant"]),
                                                int(r["seed"]))))


def _compact(name: str, r: dict[str, str]) -> dict[str, str]:
    wrench = max(int(v) for k, v in r.items() if k.startswith("wrench_auv"))
    return {"variant": name, "seed": r["seed"], "completed": r["completed"],
            "crossed": str(int(int(r["violations"]) > 0)), "steps_done": r["steps_done"],
            "wrench_max": str(wrench), "true_tail": r["tail_rms_true_e1_max"],
            "saturated": r["saturated_fraction_max"]}


def _read() -> list[dict[str, str]]:
    with open(HERE / "screen.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def fair_baseline() -> dict[int, float]:
    """Seed -> true tail of the issue's fair baseline (the 200-run study), completed runs."""
    with open(HERE / "baseline" / "montecarlo.csv", newline="") as fh:
        return {int(r["seed"]): float(r["tail_rms_true_e1_max"]) for r in csv.DictReader(fh)
                if r["completed"] == "1"}


def table() -> list[dict[str, object]]:
    """One row per variant: runs completed, crossings, the worst follower's saving (min,
    median), the true tail (median, max), thrusters at a limit (median share of steps), and
    the per-seed true-tail ratio (median, max) to its own time-triggered baseline and to the
    fair baseline, over the seeds both completed."""
    by: dict[str, dict[int, dict[str, str]]] = {}
    for r in _read():
        by.setdefault(r["variant"], {})[int(r["seed"])] = r
    fair = fair_baseline()
    out = []
    for name in (n for n in VARIANTS if n in by):
        rows = by[name]
        done = {s: r for s, r in rows.items() if r["completed"] == "1"}
        sav = [100.0 * (1 - int(r["wrench_max"]) / int(r["steps_done"])) for r in done.values()]
        true = {s: float(r["true_tail"]) for s, r in done.items()}
        own = VARIANTS[name][1]
        own_true = ({s: float(r["true_tail"]) for s, r in by[own].items()
                     if r["completed"] == "1"} if own in by else {})
        out.append({
            "variant": name, "runs": len(rows), "completed": len(done),
            "crossed": sum(int(r["crossed"]) for r in rows.values()),
            "saving_min": min(sav, default=math.nan),
            "saving_median": statistics.median(sav) if sav else math.nan,
            "true_median": statistics.median(true.values()) if true else math.nan,
            "true_max": max(true.values(), default=math.nan),
            "saturated": statistics.median(float(r["saturated"]) for r in rows.values()),
            "own": _ratios(true, own_true), "fair": _ratios(true, fair)})
    return out


def _ratios(a: dict[int, float], b: dict[int, float]) -> tuple[float, float]:
    r = sorted(a[s] / b[s] for s in a if s in b)
    return (statistics.median(r), r[-1]) if r else (math.nan, math.nan)


HEADER = ("| variant | completed | crossed | saving min / median | true tail median / max "
          "| x own time-triggered median / max | x fair baseline median / max | at a limit |\n"
          "|---|---|---|---|---|---|---|---|")


def row_text(t: dict[str, object]) -> str:
    """One variant's row of the table in docs/choices.md."""
    def pair(p: tuple[float, float]) -> str:
        return "-" if math.isnan(p[0]) else f"x{p[0]:.2f} / x{p[1]:.2f}"
    sav = ("-" if math.isnan(t["saving_min"])
           else f"{t['saving_min']:.1f} / {t['saving_median']:.1f} %")
    true = ("-" if math.isnan(t["true_median"])
            else f"{t['true_median']:.1e} / {t['true_max']:.1e}")
    return (f"| `{t['variant']}` | {t['completed']} / {t['runs']} | {t['crossed']} | {sav} "
            f"| {true} | {pair(t['own'])} | {pair(t['fair'])} | {100 * t['saturated']:.0f} % |")


def main() -> None:
    if sys.argv[1:2] == ["run"]:
        run(sys.argv[2:])
    print(HEADER)
    for t in table():
        print(row_text(t))


if __name__ == "__main__":
    main()
