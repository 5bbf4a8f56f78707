"""The 200-run studies of config/realistic.yaml side by side (their CSVs here: ``preset/``,
its fair baseline ``baseline/`` and time-triggered control with the preset's own law and
low-pass ``time_filtered/``; ``python compare.py drift2`` for the previous preset, the drift
filter at tolerance 0.008 without the resend, against the same twin; ``python compare.py
hold03`` for the one before it, the held
law at tolerance 0.04 without the drift filter, and its twin, ``hold03/``; ``python compare.py
hold0`` for the one before it, the paper's law at tolerance 0.045, and its time-triggered twin,
``hold0/``; ``python compare.py room05``
for the two with the default governor room, ``room05/``): runs completed and stopped, the
worst follower's saving, the true tail RMS e1, and the per-seed ratio of the preset's true
tail to each baseline's over the seeds both completed.

    python research/realistic_mc/compare.py
"""

from __future__ import annotations

import csv
import statistics
import sys
from pathlib import Path

HERE = Path(__file__).parent


def load(name: str, sub: str = "") -> dict[int, dict[str, str]]:
    """A study's rows by seed: ``sub/name/`` when it holds one, else ``name/`` here (the fair
    baseline does not depend on the preset's law)."""
    where = HERE / sub / name if (HERE / sub / name).is_dir() else HERE / name
    with open(where / "montecarlo.csv", newline="") as fh:
        return {int(r["seed"]): r for r in csv.DictReader(fh)}


def saving(r: dict[str, str]) -> float:
    worst = max(int(r["wrench_auv1"]), int(r["wrench_auv2"]))
    return 100.0 * (1.0 - worst / int(r["steps_done"]))


def figures(rows: dict[int, dict[str, str]]) -> dict[str, float]:
    """A study's figures: runs completed, stopped and crossing kappa, the worst follower's
    saving (min, median, runs below 90 %), the true tail RMS e1 (median, max)."""
    done = [r for r in rows.values() if r["completed"] == "1"]
    sav = [saving(r) for r in done]
    true = [float(r["tail_rms_true_e1_max"]) for r in done]
    return {"runs": len(rows), "completed": len(done), "stopped": len(rows) - len(done),
            "crossed": sum(int(r["violations"]) > 0 for r in rows.values()),
            "saving_min": min(sav), "saving_median": statistics.median(sav),
            "below_90": sum(s < 90 for s in sav), "true_median": statistics.median(true),
            "true_max": max(true)}


def ratios(a: dict[int, dict[str, str]], b: dict[int, dict[str, str]]) -> list[float]:
    """Sorted per-seed ratios of a's true tail to b's over the seeds both completed."""
    both = [s for s in a if a[s]["completed"] == "1" and s in b and b[s]["completed"] == "1"]
    return sorted(float(a[s]["tail_rms_true_e1_max"]) / float(b[s]["tail_rms_true_e1_max"])
                  for s in both)


def summary(name: str, rows: dict[int, dict[str, str]]) -> None:
    f = figures(rows)
    print(f"{name}: {f['completed']} of {f['runs']} completed, {f['stopped']} stopped "
          f"({f['crossed']} crossing kappa itself); saving min {f['saving_min']:.1f} median "
          f"{f['saving_median']:.1f} % ({f['below_90']} below 90 %); true tail "
          f"median {f['true_median']:.2e} max {f['true_max']:.2e}")


def main() -> None:
    sub = sys.argv[1] if len(sys.argv) > 1 else ""
    preset = load("preset", sub)
    summary("preset", preset)
    others = {"baseline": load("baseline", sub)}
    if sub != "room05":  # the time-triggered study with the preset's law and low-pass
        others["time_filtered"] = load("time_filtered", sub)
    for name, rows in others.items():
        summary(name, rows)
        r = ratios(preset, rows)
        print(f"true tail ratio to {name} over {len(r)} seeds: min {r[0]:.2f} median "
              f"{statistics.median(r):.2f} max {r[-1]:.2f}")


if __name__ == "__main__":
    main()
