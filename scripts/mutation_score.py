"""Score a mutmut run from its stored results (docs/mutation.md). Used by scripts/mutation.

Usage: ``python scripts/mutation_score.py OUT_DIR WALL_SECONDS`` from the project root.
Reads every mutant's verdict from mutmut's ``.meta`` files (also while a run is going on, or
after one was stopped), and writes ``OUT_DIR/results.txt`` (every mutant), ``OUT_DIR/score.txt``
(the counts; the score among the mutants some test ran, and the same for the mutants inside
kernels) and ``OUT_DIR/survivors.txt`` (each survivor or mutant without tests, with its diff).
"""

from __future__ import annotations

import collections
import json
import sys
import time
from pathlib import Path

from mutmut.mutation.data import SourceFileMutationData
from mutmut.mutation.diff_apply import get_diff_for_mutant
from mutmut.stats import status_by_exit_code
from mutmut.utils.file_utils import walk_mutatable_files

sys.path.insert(0, str(Path(__file__).parent))
from mutmut_kernels import kernel_mutant_prefixes

#: verdicts that count as a kill
KILLED = ("killed", "timeout")
#: verdicts of mutants that no test ran to the end (left out of the score)
UNSCORED = ("no tests", "skipped", "not checked")


def load_verdicts() -> tuple[dict[str, str], dict[str, Path]]:
    """``{mutant: status}`` and ``{mutant: source path}`` of every mutant mutmut generated."""
    status: dict[str, str] = {}
    where: dict[str, Path] = {}
    for path in walk_mutatable_files():
        m = SourceFileMutationData(path=path)
        for attempt in range(5):  # a running mutmut rewrites the file after every mutant
            try:
                m.load()
                break
            except json.JSONDecodeError:
                if attempt == 4:
                    raise
                time.sleep(0.2)
        for name, code in m.exit_code_by_key.items():
            status[name] = status_by_exit_code[code]
            where[name] = path
    return status, where


def score_lines(status: dict[str, str], wall: int) -> list[str]:
    """The lines of ``score.txt``."""
    counts = collections.Counter(status.values())
    killed = sum(counts[k] for k in KILLED)
    scored = sum(counts.values()) - sum(counts[k] for k in UNSCORED)
    # mutants inside kernels (functions decorated with plant_sim/jit.py's decorators)
    kernels = kernel_mutant_prefixes()
    in_kernel = {n: s for n, s in status.items() if n.rpartition("__mutmut_")[0] in kernels}
    k_counts = collections.Counter(in_kernel.values())
    k_killed = sum(k_counts[k] for k in KILLED)
    k_scored = sum(k_counts.values()) - sum(k_counts[k] for k in UNSCORED)
    k_funcs = len({n.rpartition("__mutmut_")[0] for n in in_kernel})
    return [
        f"mutants: {sum(counts.values())}",
        *(f"  {k}: {v}" for k, v in sorted(counts.items())),
        f"score: {killed}/{scored} = {100.0 * killed / max(scored, 1):.1f} % "
        "(killed + timeout over the mutants that some test ran; 'not checked' left out)",
        f"score counting 'no tests' as survivors: {killed}/{scored + counts['no tests']} = "
        f"{100.0 * killed / max(scored + counts['no tests'], 1):.1f} %",
        f"of which inside kernels: {sum(k_counts.values())} mutants "
        f"({k_counts['not checked']} not checked), score {k_killed}/{k_scored}"
        f" = {100.0 * k_killed / max(k_scored, 1):.1f} % ({k_funcs} of {len(kernels)} kernels)",
        f"wall time of this invocation: {wall} s",
    ]


def main() -> None:
    out, wall = Path(sys.argv[1]), int(sys.argv[2])
    out.mkdir(parents=True, exist_ok=True)
    status, where = load_verdicts()
    (out / "results.txt").write_text("".join(f"    {n}: {s}\n" for n, s in status.items()))
    lines = score_lines(status, wall)
    (out / "score.txt").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    with (out / "survivors.txt").open("w") as fh:
        for name, st in sorted(status.items()):
            if st in KILLED or st == "not checked":
                continue
            fh.write(f"## {name}: {st}\n{get_diff_for_mutant(name, path=where[name])}\n\n")
    print(f"survivors with their diffs: {out / 'survivors.txt'}")
    if not any(n.rpartition("__mutmut_")[0] in kernel_mutant_prefixes() for n in status):
        sys.exit("mutation: no mutant inside a kernel: mutmut skipped the decorated functions")


if __name__ == "__main__":
    main()
