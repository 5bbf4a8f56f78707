"""A seeded random sample of the core's mutants, and its score with a confidence interval
(docs/mutation.md). Used by ``scripts/mutation --sample N [SEED]``.

A full mutation run of the core takes hours on a shared 2-core machine; a sample of a few
hundred mutants, drawn at random over the whole core and stratified by file (each file gets a
share of the sample proportional to its number of mutants, largest remainders first), gives
the score with a stated uncertainty in about an hour.

Usage (from the project root, with ``NUMBA_DISABLE_JIT=1``)::

    python scripts/mutation_sample.py pick OUT_DIR N SEED   # generate the mutants, write
                                                            # OUT_DIR/sample.txt (one name a line)
    python scripts/mutation_sample.py score OUT_DIR         # OUT_DIR/sample_score.txt and
                                                            # OUT_DIR/sample_survivors.txt
    python scripts/mutation_sample.py byhand OUT_DIR SEED BUDGET [CAP]
                        # run each sampled mutant by name against its module's tests (below)

``pick`` only generates the mutants (mutmut's own generation, with kernels mutable as in
``scripts/mutmut_kernels.py``); ``scripts/mutation`` then runs exactly the sampled names. The
score is killed / (killed + survived) among the sampled mutants that some test ran, with a
Wilson 95 % interval; mutants without a covering test and mutants not run (a stopped run)
are counted apart, and bounds are given with every unrun mutant counted as killed or as a
survivor.

``byhand`` is the route for a machine too loaded for mutmut's stats phase (one pass of the
whole selection, recording which test reaches which function): in the mutants tree that
``pick`` generated, it runs each sampled mutant by name (``MUTANT_UNDER_TEST=<name>``,
``NUMBA_DISABLE_JIT=1``) against the selected test files of its own module only
(:data:`MODULE_TESTS`, fast files first), stopping at the first failure, each run capped at
CAP seconds (150 by default), in an order shuffled with SEED, until BUDGET seconds of wall
time are spent; the mutants left are "not run". Verdicts go to ``OUT_DIR/byhand.tsv`` (a
second call resumes: mutants with a verdict are not run again) and the score to
``OUT_DIR/byhand_score.txt``. A mutant that survives its module's tests may still die in the
whole selection, so its "survived" is an upper bound on the survivors.
"""

from __future__ import annotations

import collections
import math
import os
import random
import subprocess
import sys
import time
import tomllib
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).parent))

Z95 = 1.959963984540054


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a proportion k / n (95 % by default)."""
    if n == 0:
        return 0.0, 1.0
    p = k / n
    d = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / d
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    lo = 0.0 if k == 0 else max(0.0, centre - half)  # exactly 0 (1) at p = 0 (1)
    hi = 1.0 if k == n else min(1.0, centre + half)
    return lo, hi


def allocate(sizes: dict[str, int], n: int) -> dict[str, int]:
    """Proportional allocation of ``n`` over strata of ``sizes`` (largest remainders)."""
    total = sum(sizes.values())
    n = min(n, total)
    exact = {k: n * v / total for k, v in sizes.items()}
    out = {k: math.floor(x) for k, x in exact.items()}
    for k in sorted(exact, key=lambda k: (out[k] - exact[k], k))[:n - sum(out.values())]:
        out[k] += 1
    return out


def stratified_sample(names_by_file: dict[str, list[str]], n: int, seed: int) -> list[str]:
    """``n`` names, each file's share drawn uniformly from its sorted names by a generator
    seeded with ``seed`` (the same seed and mutants give the same sample)."""
    rng = random.Random(seed)
    share = allocate({f: len(v) for f, v in names_by_file.items()}, n)
    out: list[str] = []
    for f in sorted(names_by_file):
        out += rng.sample(sorted(names_by_file[f]), share[f])
    return out


def _generate() -> None:
    """Generate every mutant as ``mutmut run`` does, without running any test."""
    import mutmut_kernels
    from mutmut import __main__ as m
    from mutmut.configuration import config

    mutmut_kernels.patch()
    mutmut_kernels.self_check()
    config()
    Path(m.get_mutants_dir()).mkdir(parents=True, exist_ok=True)
    m.copy_src_dir()
    m.copy_also_copy_files()
    m.setup_source_paths()
    m.store_lines_covered_by_tests()
    m.create_mutants(1)


def pick(out: Path, n: int, seed: int) -> list[str]:
    from mutation_score import load_verdicts

    _generate()
    _, where = load_verdicts()
    by_file: dict[str, list[str]] = collections.defaultdict(list)
    for name, path in where.items():
        by_file[str(path)].append(name)
    sample = stratified_sample(by_file, n, seed)
    out.mkdir(parents=True, exist_ok=True)
    (out / "sample.txt").write_text("".join(f"{s}\n" for s in sample))
    sizes = {f: len(v) for f, v in by_file.items()}
    (out / "sample_strata.txt").write_text("".join(
        f"{f}\t{sizes[f]}\n" for f in sorted(sizes)))
    print(f"mutation: sampled {len(sample)} of {sum(sizes.values())} mutants over "
          f"{len(sizes)} files (seed {seed}): {out / 'sample.txt'}")
    return sample


def score(out: Path) -> list[str]:
    from mutation_score import KILLED, load_verdicts
    from mutmut.mutation.diff_apply import get_diff_for_mutant
    from mutmut_kernels import kernel_mutant_prefixes

    sample = (out / "sample.txt").read_text().split()
    sizes = {f: int(c) for f, c in (line.split("\t") for line in
                                    (out / "sample_strata.txt").read_text().splitlines())}
    status, where = load_verdicts()
    kernels = kernel_mutant_prefixes()
    rows: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    kern = collections.Counter()
    for name in sample:
        st = status.get(name, "not checked")
        st = "killed" if st in KILLED else st
        rows[str(where.get(name, "?"))][st] += 1
        if name.rpartition("__mutmut_")[0] in kernels:
            kern[st] += 1
    total = collections.Counter()
    for c in rows.values():
        total.update(c)
    k, s = total["killed"], total["survived"]
    unrun = sum(v for key, v in total.items() if key not in ("killed", "survived"))
    lo, hi = wilson(k, k + s)
    # stratified estimate: each file weighted by its share of all mutants
    n_all = sum(sizes.values())
    est, var = 0.0, 0.0
    for f, c in rows.items():
        nh = c["killed"] + c["survived"]
        if nh == 0:
            continue
        w = sizes.get(f, 0) / n_all
        ph = c["killed"] / nh
        est += w * ph
        fpc = 1.0 - nh / max(sizes.get(f, nh), 1)
        var += w * w * ph * (1 - ph) / max(nh - 1, 1) * fpc
    weight_scored = sum(sizes.get(f, 0) for f, c in rows.items()
                        if c["killed"] + c["survived"]) / n_all
    est = est / weight_scored if weight_scored else 0.0
    half = Z95 * math.sqrt(var) / weight_scored if weight_scored else 1.0
    lines = [
        f"sample: {len(sample)} of {n_all} mutants (stratified by file; seed in sample.txt's "
        "run)",
        *(f"  {key}: {v}" for key, v in sorted(total.items())),
        f"score: {k}/{k + s} = {100.0 * k / max(k + s, 1):.1f} % (killed + timeout over the "
        f"sampled mutants some test ran), Wilson 95 % interval {100 * lo:.1f}-{100 * hi:.1f} %",
        f"stratified estimate (files weighted by their mutants): {100 * est:.1f} % "
        f"+- {100 * half:.1f} % (95 %)",
        f"bounds with the {unrun} sampled mutants not scored (no tests, not checked) counted as "
        f"survivors / as killed: {100.0 * k / max(k + s + unrun, 1):.1f} % / "
        f"{100.0 * (k + unrun) / max(k + s + unrun, 1):.1f} %",
        f"inside kernels: {kern['killed']}/{kern['killed'] + kern['survived']} "
        f"({sum(kern.values())} sampled)",
        "per file (mutants in the core, sampled, killed, survived, other):",
    ]
    for f in sorted(rows):
        c = rows[f]
        other = sum(v for key, v in c.items() if key not in ("killed", "survived"))
        lines.append(f"  {f}: {sizes.get(f, '?')} {sum(c.values())} {c['killed']} "
                     f"{c['survived']} {other}")
    (out / "sample_score.txt").write_text("\n".join(lines) + "\n")
    with (out / "sample_survivors.txt").open("w") as fh:
        for name in sorted(sample):
            st = status.get(name, "not checked")
            if st in KILLED or st == "not checked":
                continue
            fh.write(f"## {name}: {st}\n{get_diff_for_mutant(name, path=where[name])}\n\n")
    print("\n".join(lines))
    return lines


#: The selected test files run against a mutant of each module, fast unit tests first and the
#: engine's pinned runs last (``byhand``). Keys are module names or package prefixes (the
#: longest matching key wins); a module with no key runs the whole selection.
MODULE_TESTS: dict[str, tuple[str, ...]] = {
    "plant_sim.model": ("test_model", "test_singular_agrees_with_check_attitude",
                        "test_integrate", "test_kernels_mutants"),
    "plant_sim.integrate": ("test_integrate", "test_model", "test_kernels_mutants"),
    "plant_sim.disturbance": ("test_model", "test_integrate", "test_observers",
                              "test_kernels_mutants"),
    "plant_sim.link": ("test_kernels_mutants", "test_lockstep", "test_engine"),
    "plant_sim.noise": ("test_counter_rng", "test_kernels_mutants", "test_lockstep"),
    "plant_sim.counter_rng": ("test_counter_rng", "test_kernels_mutants"),
    "plant_sim.plant": ("test_model", "test_integrate", "test_kernels_mutants",
                        "test_thruster_lag"),
    "plant_sim.thrusters": ("test_thrusters", "test_governor", "test_thruster_lag"),
    "auv_formation.observers": ("test_observers", "test_observer_open_loop",
                                "test_implicit_observer", "test_implicit_zoh",
                                "test_implicit_rates", "test_kernels_mutants"),
    "auv_formation.sig": ("test_controller", "test_observers", "test_kernels_mutants"),
    "auv_formation.barrier": ("test_controller", "test_implicit_law", "test_held_law",
                              "test_kernels_mutants"),
    "auv_formation.controller": ("test_controller", "test_implicit_law",
                                 "test_implicit_point_bracket", "test_held_law",
                                 "test_kernels_mutants"),
    "auv_formation.law_gains": ("test_controller", "test_implicit_law", "test_held_law",
                                "test_kernels_mutants"),
    "auv_formation.triggers": ("test_triggers", "test_triggers_message",
                               "test_integral_rule_bound", "test_integral_reference_raw",
                               "test_triggers_filter",
                               "test_trigger_cap", "test_kernels_mutants"),
    "auv_formation.event_controller": ("test_kernels_mutants", "test_delayed_controller_wrapper",
                                       "test_thruster_lag", "test_engine"),
    "auv_formation.governor": ("test_governor_reference_edges", "test_governor",
                               "test_governor_profile"),
    "auv_formation.governor_plan": ("test_governor", "test_governor_profile",
                                    "test_governor_room"),
    "auv_formation.accumulators": ("test_metrics", "test_kernels_mutants", "test_lockstep"),
    "auv_formation.lockstep": ("test_kernels_mutants", "test_signal_selection", "test_lockstep",
                               "test_engine"),
    "auv_formation.stepper": ("test_kernels_mutants", "test_implicit_observer",
                              "test_thruster_lag", "test_lockstep"),
    "auv_formation.engine": ("test_kernels_mutants", "test_batch_violations",
                             "test_signal_selection", "test_lockstep", "test_engine"),
    "auv_formation.theory": ("test_theory",),
    "auv_formation.metrics": ("test_metrics", "test_engine"),
    "auv_formation.leader": ("test_leader", "test_leader_serpentine", "test_leader_config",
                             "test_controller"),
    "auv_formation.initial_state": ("test_observers", "test_implicit_observer",
                                    "test_kernels_mutants", "test_governor"),
    "auv_formation.result": ("test_truncated_result", "test_batch_violations",
                             "test_signal_selection", "test_triggers_message", "test_engine"),
    "auv_formation.thruster_summary": ("test_thrusters", "test_thruster_lag", "test_governor"),
    "auv_formation.config.thrusters": ("test_thruster_layout_errors", "test_thrusters",
                                       "test_governor", "test_thruster_lag"),
}

#: The functions every engine step calls (their mutants are the expensive ones).
HOT_FUNCTIONS = frozenset({
    "run_steps", "_inputs", "rk4_row", "derivatives_into", "accumulate_row", "advance_rows",
    "_law_rows", "_pair_rows", "law_row", "control_row", "simulate",
})


def mutant_module(name: str) -> str:
    """``plant_sim.plant`` of ``plant_sim.plant.xǁPlantǁ__init____mutmut_4``."""
    head = name.rpartition("__mutmut_")[0]
    return head.rpartition(".")[0]


def mutant_function(name: str) -> str:
    """The function's own name: ``__init__`` of the name above, ``rk4_row`` of
    ``plant_sim.integrate.x_rk4_row__mutmut_3``."""
    last = name.rpartition("__mutmut_")[0].rpartition(".")[2]
    return last.rpartition("ǁ")[2] if "ǁ" in last else last.removeprefix("x_")


def module_tests(module: str, selection: list[str]) -> list[str]:
    """The selected test files for a mutant of ``module`` (:data:`MODULE_TESTS`)."""
    keys = [k for k in MODULE_TESTS if module == k or module.startswith(k + ".")]
    if not keys:
        return list(selection)
    files = [f"tests/{t}.py" for t in MODULE_TESTS[max(keys, key=len)]]
    missing = [f for f in files if f not in selection]
    if missing:
        sys.exit(f"mutation_sample: {missing} are not in [tool.mutmut]'s test selection")
    return files


def _mutmut_config() -> dict[str, Any]:
    """``[tool.mutmut]`` of pyproject.toml (run from the project root)."""
    cfg: dict[str, Any] = tomllib.loads(Path("pyproject.toml").read_text())["tool"]["mutmut"]
    return cfg


def run_one(name: str, files: list[str], mutants: Path, pytest_args: list[str],
            cap: float) -> tuple[str, float]:
    """Run ``name`` against ``files`` in the mutants tree with ``[tool.mutmut]``'s
    ``pytest_add_cli_args``: (verdict, seconds)."""
    env = dict(os.environ, MUTANT_UNDER_TEST=name, NUMBA_DISABLE_JIT="1")
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", *pytest_args, *files]
    t0 = time.monotonic()
    try:
        run = subprocess.run(cmd, cwd=mutants, env=env, capture_output=True, text=True,
                             timeout=cap)
    except subprocess.TimeoutExpired:
        return "timeout", time.monotonic() - t0
    rc = run.returncode
    # pytest's 2 is "interrupted": with -x, also a test module that fails to import (a
    # mutant called at import time, e.g. a module-level constant built by a mutated function)
    if rc == 2 and "during collection" in run.stdout:
        rc = 1
    verdict = {0: "survived", 1: "killed", 5: "no tests"}.get(rc, f"error {rc}")
    return verdict, time.monotonic() - t0


def byhand(out: Path, seed: int, budget: float, cap: float = 150.0) -> list[str]:
    """Run the sampled mutants by name against their modules' tests (module docstring)."""
    cfg = _mutmut_config()
    mutants = Path(cfg["mutants_dir"])
    selection = list(cfg["pytest_add_cli_args_test_selection"])
    args = list(cfg["pytest_add_cli_args"])
    sample = (out / "sample.txt").read_text().split()
    order = sorted(sample)
    random.Random(seed).shuffle(order)
    tsv = out / "byhand.tsv"
    done: dict[str, tuple[str, float]] = {}
    if tsv.exists():
        for line in tsv.read_text().splitlines():
            n, v, sec, _ = line.split("\t")
            done[n] = (v, float(sec))
    # the setup check mutmut makes: with every trampoline failing, a test must fail
    check, _ = run_one("fail", ["tests/test_model.py"], mutants, args, cap)
    if check != "killed":
        sys.exit(f"mutation_sample: MUTANT_UNDER_TEST=fail gave {check!r}: the tests do not "
                 f"run the mutants tree {mutants}")
    t0 = time.monotonic()
    with tsv.open("a") as fh:
        for name in order:
            if name in done:
                continue
            if time.monotonic() - t0 >= budget:
                break
            files = module_tests(mutant_module(name), selection)
            verdict, sec = run_one(name, files, mutants, args, cap)
            done[name] = (verdict, sec)
            fh.write(f"{name}\t{verdict}\t{sec:.1f}\t{' '.join(files)}\n")
            fh.flush()
            print(f"{verdict:>9} {sec:6.1f} s  {name}", flush=True)
    return byhand_score(out, sample, done)


def byhand_score(out: Path, sample: list[str],
                 done: dict[str, tuple[str, float]]) -> list[str]:
    """``OUT_DIR/byhand_score.txt``: counts, the score with its Wilson interval, the hot
    functions apart, and the seconds spent."""
    total: collections.Counter[str] = collections.Counter()
    hot: collections.Counter[str] = collections.Counter()
    for name in sample:
        v = done.get(name, ("not run", 0.0))[0]
        total[v] += 1
        if mutant_function(name) in HOT_FUNCTIONS:
            hot[v] += 1
    k, s = total["killed"], total["survived"]
    lo, hi = wilson(k, k + s)
    secs = [sec for n, (_, sec) in done.items() if n in sample]
    lines = [
        f"sample: {len(sample)} mutants, {len(secs)} run by hand against their module's tests",
        *(f"  {key}: {v}" for key, v in sorted(total.items())),
        f"score: {k}/{k + s} = {100.0 * k / max(k + s, 1):.1f} % (killed over killed + "
        f"survived; timeouts, errors and not run left out), Wilson 95 % interval "
        f"{100 * lo:.1f}-{100 * hi:.1f} %",
        f"hot step-loop functions: {hot['killed']}/{hot['killed'] + hot['survived']} "
        f"({sum(hot.values())} sampled: " + ", ".join(f"{key} {v}" for key, v in
                                                      sorted(hot.items())) + ")",
        f"seconds spent on mutants: {sum(secs):.0f} ({sum(secs) / max(len(secs), 1):.1f} s "
        "per mutant)",
    ]
    (out / "byhand_score.txt").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return lines


def main() -> None:
    cmd, out = sys.argv[1], Path(sys.argv[2])
    if cmd == "pick":
        pick(out, int(sys.argv[3]), int(sys.argv[4]))
    elif cmd == "score":
        score(out)
    elif cmd == "byhand":
        cap = float(sys.argv[5]) if len(sys.argv) > 5 else 150.0
        byhand(out, int(sys.argv[3]), float(sys.argv[4]), cap)
    else:
        sys.exit(f"mutation_sample: unknown command {cmd!r} (pick, score, byhand)")


if __name__ == "__main__":
    main()
