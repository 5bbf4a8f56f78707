"""Which runs of the two 200-run studies of config/realistic.yaml with the default governor
room (``thrusters.room`` 0.05, the studies in ``room05/``) stop early: their governed room.
Each run's draw is rebuilt (the study's seed, ``--margin 0.05``, room 0.05) and its room
``kappa1 - D`` of auv2's surge channel, the channel every early stop is in, is set against
whether the run stopped in its first 10 s (its CSV in ``room05/``). These rooms are why
config/realistic.yaml now asks ``thrusters.room: 0.25`` (docs/choices.md).

    python research/realistic_mc/rooms.py
"""

from __future__ import annotations

import csv
import statistics
from pathlib import Path

from auv_formation.config import load_config
from auv_formation.montecarlo.draws import drawn_scenario
from auv_formation.montecarlo.spec import DrawSpec
from plant_sim.thruster_layout import A_GOV_K

HERE = Path(__file__).parent
CONFIG = HERE.parents[1] / "config" / "realistic.yaml"
EARLY_STEPS = 1000  # 10 s: the governed transient lasts 7-9 s


def rooms(seeds: range) -> dict[int, float]:
    """auv2's surge room kappa1 - D (m) of each seed's draw."""
    cfg = load_config(CONFIG, ["simulation.duration=1.0", "thrusters.room=0.05"])
    return {s: float(drawn_scenario(cfg, DrawSpec(margin=0.05), s)[0].act[1][A_GOV_K][0])
            for s in seeds}


def main() -> None:
    room = rooms(range(200))
    for name in ("preset", "baseline"):
        with open(HERE / "room05" / name / "montecarlo.csv", newline="") as fh:
            rows = list(csv.DictReader(fh))
        early = {int(r["seed"]) for r in rows
                 if r["completed"] != "1" and int(r["steps_done"]) < EARLY_STEPS}
        stop = sorted(room[s] for s in early)
        ran = sorted(room[s] for s in room if s not in early)
        print(f"{name}: {len(early)} stop in the first {EARLY_STEPS // 100} s, room median "
              f"{statistics.median(stop):.3f} m, max {stop[-1]:.3f} m; the {len(ran)} others "
              f"median {statistics.median(ran):.3f} m, min {ran[0]:.3f} m; others with a room "
              f"below the largest of a stopped run: {sum(r < stop[-1] for r in ran)}")


if __name__ == "__main__":
    main()
