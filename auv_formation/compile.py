"""Compile what a command uses, once, on both cores, before anything time-critical starts.

The first run after an install (or after a kernel's source changed) compiles the numba kernels
and caches them on disk (:mod:`plant_sim.jit`); later processes load them from the cache. The
kernels are compiled in *stages* of the *kind* of the run (the stages, the kinds and the
twins they compile: :mod:`auv_formation.compile_stages`).

The loops call the kernels of ``plant_loop`` (the plant's kernels as a loop calls them; the
plant node's ``plant`` adds its whole-plant kernels) and ``follower`` and find them in the
cache, so these two compile first, side by side in two processes (this one and a helper
started with ``python -m auv_formation.compile STAGE``), and the loop after them: numba
compiles a callee in the caller's process when it is not in the cache, so the loop cannot
start earlier (a process compiling it from an empty cache compiles every callee too: 21.7
CPU-s against 5.9; docs/performance.md, "Cold start, part 5"). Every entry point calls
:func:`ensure_compiled` with the stages it needs (``simulate``: engine and kinematics; the
launcher: plant and follower, before it starts the node processes, which then load them; a
node started alone: its own stage); a stage already in the cache costs nothing. ``bench``
reports what a cold start costs per command. The engine itself never compiles ahead: this
module stands above it (it runs the engine to compile it).
"""

from __future__ import annotations

import functools
import os
import subprocess
import sys
import time
from collections.abc import Callable, Iterable
from typing import Any

from auv_formation.compile_stages import (
    ALL_STAGES,
    FLAVOURED,
    STAGES,
    Stage,
    flavoured,
    kind_of,
)

__all__ = ["ALL_STAGES", "FLAVOURED", "STAGES", "Stage", "cold_stages", "compile_kernels",
           "ensure_compiled", "flavoured", "kind_of", "stage_order"]

#: How long a helper process may take to compile one stage (s): ten times the slowest stage
#: measured on a loaded 2-core machine.
HELPER_TIMEOUT_S = 1800.0






def stage_order(names: Iterable[str]) -> list[str]:
    """``names`` and every stage they need, each after what it needs."""
    out: list[str] = []

    def add(n: str) -> None:
        if n not in STAGES:
            raise ValueError(f"unknown compile stage {n!r} (one of {', '.join(STAGES)})")
        for m in STAGES[n].needs:
            add(m)
        if n not in out:
            out.append(n)

    for n in names:
        add(n)
    return out


def _in_cache(dispatcher: Any) -> bool | None:
    """Whether numba's on-disk cache holds a compiled version of ``dispatcher`` for this
    source, this CPU and this numba (None: cannot tell). Reads numba's cache index (numba
    keys it on the signature, the CPU and the function's bytecode; a changed source file
    empties it)."""
    try:
        cache = dispatcher._cache
        codegen = dispatcher.targetctx.codegen()
        index = cache._cache_file._load_index()
        _, magic, code = cache._index_key(None, codegen)
    except (AttributeError, TypeError):  # another numba's cache: the first call will tell
        return None
    return any(key[1] == magic and key[2] == code for key in index)


def cold_stages(names: Iterable[str]) -> list[str]:
    """The stages of ``names`` (and what they need) whose kernels are not all in the cache;
    none when the JIT is off (``NUMBA_DISABLE_JIT=1``)."""
    from plant_sim.jit import jit_enabled

    if not jit_enabled():
        return []
    return [n for n in stage_order(names)
            if not all(_in_cache(k) is not False for k in STAGES[n].kernels())]


def _helper(name: str) -> subprocess.Popen:
    # its output is not read: a helper that fails has its stage run again here, with the error
    return subprocess.Popen([sys.executable, "-m", "auv_formation.compile", name],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def compile_kernels(names: Iterable[str] | None = None, progress: bool = False,
                    processes: int | None = None, only_cold: bool = False) -> float:
    """Compile (or load from the cache) the kernels of the stages ``names`` (default: all)
    and of the stages they need; return the wall time it took (s).

    Stages whose ``needs`` are done run at once, up to ``processes`` at a time (default: the
    CPU count, at most 3): one in this process, the others in helper processes, which leave
    their kernels in the cache. ``only_cold`` skips the stages already in the cache (their
    kernels are then loaded by their first call). ``progress`` shows a bar over the stages.
    """
    t0 = time.perf_counter()
    order = stage_order(ALL_STAGES if names is None else names)
    cold = set(cold_stages(order))
    pending = [n for n in order if n in cold or not only_cold]
    slots = max(1, min(3, os.cpu_count() or 1) if processes is None else processes)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(pending), desc="compiling kernels (once per install)",
                   unit="stage", leave=False,
                   bar_format="{desc}: {n}/{total} stages [{elapsed}]{postfix}")
    done = set(order) - set(pending)
    helpers: dict[str, tuple[subprocess.Popen, float]] = {}

    def finish(name: str) -> None:
        done.add(name)
        if bar is not None:
            bar.update(1)

    try:
        while pending or helpers:
            ready = sorted((n for n in pending if all(m in done for m in STAGES[n].needs)),
                           key=lambda n: -STAGES[n].cpu_s)  # the longest here
            # a cold stage goes to a helper when this process has another one to do
            for n in [r for r in ready if r in cold][1:]:
                if len(helpers) + 1 >= slots:
                    break
                helpers[n] = (_helper(n), time.monotonic())
                pending.remove(n)
                ready.remove(n)
            if bar is not None:
                bar.set_postfix_str(", ".join([*ready[:1], *helpers]))
            if ready:
                STAGES[ready[0]].run()
                pending.remove(ready[0])
                finish(ready[0])
                continue
            _wait_for_helper(helpers, finish)
    finally:
        for proc, _ in helpers.values():
            proc.kill()
            proc.wait()
        if bar is not None:
            bar.close()
    return time.perf_counter() - t0


def _wait_for_helper(helpers: dict[str, tuple[subprocess.Popen, float]],
                     finish: Callable[[str], None]) -> None:
    """Wait for the first helper to end; a helper that failed has its stage run here (where
    its error, if it is one, is raised with its own traceback)."""
    while True:
        for name, (proc, started) in list(helpers.items()):
            code = proc.poll()
            if code is None:
                if time.monotonic() - started > HELPER_TIMEOUT_S:
                    raise TimeoutError(f"compiling the kernels of stage {name!r} in a helper "
                                       f"process (pid {proc.pid}) took over "
                                       f"{HELPER_TIMEOUT_S:.0f} s")
                continue
            del helpers[name]
            if code != 0:
                STAGES[name].run()
            finish(name)
            return
        time.sleep(0.05)


def ensure_compiled(*names: str) -> None:
    """Called by the entry points before their first step with the stages they use (default:
    all): when some are not in the cache (the first run after an install or an upgrade),
    compile them now, on both cores, with a note and a progress bar on stderr, instead of a
    silent wait inside the first step. Once per process and set of stages."""
    _ensure(tuple(sorted(names or ALL_STAGES)))


@functools.cache
def _ensure(names: tuple[str, ...]) -> None:
    cold = cold_stages(names)
    if cold:
        print(f"compiling the numerical kernels ({', '.join(cold)}): once after an install "
              "or an upgrade (10-60 s)", file=sys.stderr)
        compile_kernels(names, progress=sys.stderr.isatty(), only_cold=True)


def main(argv: list[str] | None = None) -> int:
    """``python -m auv_formation.compile STAGE...``: compile the stages given (a helper of
    :func:`compile_kernels`), or all of them."""
    names = (sys.argv[1:] if argv is None else argv) or list(ALL_STAGES)
    for n in names:
        if n not in STAGES:
            print(f"compile: unknown stage {n!r} (one of {', '.join(STAGES)})",
                  file=sys.stderr)
            return 2
    for n in names:
        STAGES[n].run()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
