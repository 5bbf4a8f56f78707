"""The realistic impairments (2 cm / 0.1 deg pose noise, 10 % loss, 50 ms delay with the delay
model, hover6 thrusters with the governor) on the paper scenario and survey: trigger variants
against their fair baseline (time-triggered, the same observer and gamma, the paper's law,
the same impairments and seeds).

    .venv/bin/python research/realistic.py --seeds 1 2 3 4 5 --variant NAME=KEY=V,KEY=V ...

Printed per (scenario, seed, variant): the worst follower's saving, the worst TRUE tail RMS
e1 (second half; eta - x0 + P), its ratio to the fair baseline's, crossings.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from auv_formation.config import load_config
from auv_formation.engine import simulate_metrics

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = {"paper": ROOT / "config" / "efficient.yaml", "survey": ROOT / "config" / "survey.yaml"}
DEG = 0.017453292519943295
IMPAIRMENTS = [
    f"sensors.pose_noise_std=[0.02,0.02,0.02,{0.1 * DEG!r},{0.1 * DEG!r}]",
    "transport.drop_probability=0.1", "transport.delay_steps=5",
    "controller.link_delay_steps=5",
    "thrusters.enabled=true", "thrusters.layout=hover6", "thrusters.law=governor",
    "thrusters.budget=0.5",
]
#: survey on hover6: its vehicles start at rest behind a 0.5 m/s leader, which the governor
#: cannot plan inside its bounds (the configuration check refuses it), and auv4's y error
#: cannot be kept inside kappa1 = 0.5 m by any input: clip law, auv4 starts on y
SCENARIO_OVERRIDES = {"paper": [],
                      "survey": ["thrusters.law=clip", "followers[3].initial_error[1]=0.0"]}
PAPER_LAW = ["controller.hold=0.0", "controller.hold_terms=both", "controller.coupling_rate=0.0"]


def run(path: Path, over: list[str]) -> dict:
    cfg = load_config(path, over)
    bm = simulate_metrics([cfg], progress=False)
    fms = bm.followers[0]
    done = bm.steps_done[0] == cfg.simulation.steps and bm.stop_reasons[0] is None
    return {
        "saving": min(float(f.wrench_reduction_pct) for f in fms),
        "msgs": [int(f.wrench_messages) for f in fms],
        "true": max(max(f.tail_rms_e1_true) for f in fms) if done else float("nan"),
        "viol": int(sum(f.constraint_violations for f in fms)),
        "done": done, "reason": bm.stop_reasons[0],
    }


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    p.add_argument("--scenarios", nargs="+", default=list(SCENARIOS))
    p.add_argument("--base", default="", help="overrides common to baseline and variants")
    p.add_argument("--variant", action="append", default=[], metavar="NAME=K=V,K=V")
    p.add_argument("--steps", type=int, default=0)
    p.add_argument("--out", default="")
    p.add_argument("--no-thrusters", action="store_true",
                   help="noise, loss and delay only (unlimited input)")
    a = p.parse_args()
    common = [s for s in a.base.split(",") if s]
    impairments = IMPAIRMENTS[:4] if a.no_thrusters else IMPAIRMENTS
    if a.steps:
        common.append(f"simulation.duration={a.steps * 0.01}")
    variants = {}
    for v in a.variant:
        name, _, rest = v.partition("=")
        variants[name] = [s for s in rest.split(",") if s]
    rows = []
    for sc in a.scenarios:
        for seed in a.seeds:
            seeds = [f"sensors.seed={seed}", f"transport.seed={seed}"]
            seeds += [] if a.no_thrusters else SCENARIO_OVERRIDES[sc]
            base = run(SCENARIOS[sc], impairments + common + seeds + PAPER_LAW
                       + ["trigger.mode=time"])
            print(f"{sc:7s} s{seed} baseline true {base['true']:.3e} viol {base['viol']}",
                  flush=True)
            for name, over in variants.items():
                r = run(SCENARIOS[sc], impairments + common + seeds + over)
                ratio = r["true"] / base["true"]
                print(f"{sc:7s} s{seed} {name:24s} {r['saving']:5.1f} % true {r['true']:.3e}"
                      f" x{ratio:.2f} viol {r['viol']} {r['reason'] or ''}", flush=True)
                rows.append({"scenario": sc, "seed": seed, "variant": name, "base": base, **r,
                             "ratio": ratio})
    if a.out:
        Path(a.out).write_text(json.dumps(rows, indent=1))
    by = {}
    for r in rows:
        by.setdefault((r["scenario"], r["variant"]), []).append(r)
    for (sc, name), rs in by.items():
        print(f"SUMMARY {sc:7s} {name:24s} saving {min(r['saving'] for r in rs):5.1f}-"
              f"{max(r['saving'] for r in rs):5.1f} %  ratio x{min(r['ratio'] for r in rs):.2f}-"
              f"{max(r['ratio'] for r in rs):.2f}  viol {sum(r['viol'] for r in rs)}",
              file=sys.stderr)


if __name__ == "__main__":
    main()
