"""The two 200-run studies of config/realistic.yaml side by side (their CSVs here,
``preset/`` and ``baseline/``; ``python compare.py room05`` for the two with the default
governor room, ``room05/``): runs completed and stopped, the worst follower's saving, the
true tail RMS e1, and the per-seed ratio of the preset's true tail to its fair baseline's over
the seeds both completed.

    python research/realistic_mc/compare.py
"""

from __future__ import annotations

import csv
import statistics
import sys
from pathlib import Path

HERE = Path(__file__).parent
SUB = sys.argv[1] if len(sys.argv) > 1 else ""


def load(name: str) -> dict[int, dict[str, str]]:
    with open(HERE / SUB / name / "montecarlo.csv", newline="") as fh:
        return {int(r["seed"]): r for r in csv.DictReader(fh)}


def saving(r: dict[str, str]) -> float:
    worst = max(int(r["wrench_auv1"]), int(r["wrench_auv2"]))
    return 100.0 * (1.0 - worst / int(r["steps_done"]))


def summary(name: str, rows: dict[int, dict[str, str]]) -> None:
    done = [r for r in rows.values() if r["completed"] == "1"]
    sav = [saving(r) for r in done]
    true = [float(r["tail_rms_true_e1_max"]) for r in done]
    crossed = sum(int(r["violations"]) > 0 for r in rows.values())
    print(f"{name}: {len(done)} of {len(rows)} completed, {len(rows) - len(done)} stopped "
          f"({crossed} crossing kappa itself); saving min {min(sav):.1f} median "
          f"{statistics.median(sav):.1f} % ({sum(s < 90 for s in sav)} below 90 %); true tail "
          f"median {statistics.median(true):.2e} max {max(true):.2e}")


def main() -> None:
    preset, base = load("preset"), load("baseline")
    summary("preset", preset)
    summary("baseline", base)
    both = [s for s in preset if preset[s]["completed"] == "1" and base[s]["completed"] == "1"]
    ratio = sorted(float(preset[s]["tail_rms_true_e1_max"]) / float(base[s]["tail_rms_true_e1_max"])
                   for s in both)
    print(f"true tail ratio over {len(both)} seeds: min {ratio[0]:.2f} median "
          f"{statistics.median(ratio):.2f} max {ratio[-1]:.2f}")


if __name__ == "__main__":
    main()
