"""The study runner: runs in chunks, each chunk one call of the compiled batch engine.

A chunk is a list of run seeds. :func:`run_chunk` draws every run of it
(:func:`~auv_formation.montecarlo.draws.drawn_scenario`), stacks them as the rows of one batch
(:func:`~auv_formation.scenario.stack_scenarios`: each run a group that stops alone) and runs
it with :func:`~auv_formation.engine.simulate_metrics`, parallel over runs on numba's threads,
keeping only the accumulated figures of merit (memory O(runs)). :func:`run_study` runs the
chunks in this process, or, given a scheduler address, sends each chunk to a Dask distributed
cluster as one task (``pip install .[cluster]``); both give the same rows, in run order.
"""

from __future__ import annotations

import hashlib
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from auv_formation.config import ScenarioConfig
from auv_formation.montecarlo.draws import drawn_scenario
from auv_formation.montecarlo.rows import make_row
from auv_formation.montecarlo.spec import DEFAULT_CHUNK, DEFAULT_STALL_S, DrawSpec

__all__ = ["ChunkResult", "LostChunk", "SchedulerError", "StudyIncompleteError", "StudyResult",
           "chunks_of", "code_digest", "run_chunk", "run_study"]

#: How long connecting to a Dask scheduler may take (s).
CONNECT_TIMEOUT_S = 20.0
#: How long a scheduler may have no worker before the study gives up (s).
WORKER_TIMEOUT_S = 60.0

_ROOT = Path(__file__).resolve().parents[2]
_LOCK = threading.Lock()


def code_digest() -> str:
    """A digest of this installation's Python sources (auv_formation, plant_sim): a Dask
    worker must run the same code as the client, or its rows would not be this study's."""
    h = hashlib.sha256()
    for pkg in ("auv_formation", "plant_sim"):
        for p in sorted((_ROOT / pkg).rglob("*.py")):
            h.update(str(p.relative_to(_ROOT)).encode())
            h.update(p.read_bytes())
    return h.hexdigest()[:16]


@dataclass
class ChunkResult:
    """The rows of one chunk and what it cost."""

    rows: list[dict[str, object]]
    wall_s: float  # the batch engine's wall time (s)
    draw_s: float  # drawing and stacking the scenarios (s)
    cpu_s: float  # process CPU time of the chunk (s)
    digest: str
    host: str
    worker: str = ""  # the Dask worker's address ("" in-process)


def chunks_of(seeds: Sequence[int], size: int,
              runs: Sequence[int] | None = None) -> list[tuple[int, list[int]]]:
    """(index of the first run, seeds) of every chunk: at most ``size`` runs whose indices
    (``runs``, default 0, 1, ...) follow each other (a resumed study's missing runs may
    have gaps)."""
    runs = list(range(len(seeds))) if runs is None else list(runs)
    out: list[tuple[int, list[int]]] = []
    for i, (run, seed) in enumerate(zip(runs, seeds, strict=True)):
        if out and len(out[-1][1]) < size and runs[i - 1] == run - 1:
            out[-1][1].append(int(seed))
        else:
            out.append((int(run), [int(seed)]))
    return out


def run_chunk(cfg: ScenarioConfig, spec: DrawSpec, seeds: Sequence[int], first_run: int,
              threads: int | None = None) -> ChunkResult:
    """Draw, stack and run the runs ``seeds`` (run indices from ``first_run``); their rows."""
    import socket

    import numba

    from auv_formation.compile import ensure_compiled, flavoured
    from auv_formation.engine import simulate_metrics
    from auv_formation.scenario import stack_scenarios

    if threads is not None:
        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    # once per process (this one, or a Dask worker's)
    ensure_compiled(*flavoured(("batch",), [cfg]))
    c0, t0 = time.process_time(), time.perf_counter()
    drawn = [drawn_scenario(cfg, spec, s) for s in seeds]
    stacked, _ = stack_scenarios([sc for sc, _ in drawn])
    draw_s = time.perf_counter() - t0
    with np.errstate(all="ignore"):  # a diverging run stops with its reason, not warnings
        bm = simulate_metrics(stacked, progress=False)
    rows = []
    steps = cfg.simulation.steps
    for g, (sc, draw) in enumerate(drawn):
        rows.append(make_row(first_run + g, draw, sc.names, sc.gains.kappa1, sc.gains.kappa2,
                             bm.followers[g], bm.e1_settling_s[g], steps, bm.steps_done[g],
                             unstacked_reason(bm.stop_reasons[g], g),
                             bm.thrusters[g] if bm.thrusters else None))
    return ChunkResult(rows=rows, wall_s=bm.wall_s, draw_s=draw_s,
                       cpu_s=time.process_time() - c0, digest=code_digest(),
                       host=socket.gethostname())


def unstacked_reason(reason: str | None, g: int) -> str | None:
    """A batch's stop reason names follower ``g/name`` (its place in the batch); a run's row
    names the follower as the run knows it."""
    return None if reason is None else reason.replace(f"follower {g}/", "follower ")


def _dask_chunk(cfg: ScenarioConfig, spec: DrawSpec, seeds: list[int],
                first_run: int) -> ChunkResult:
    """One chunk on a Dask worker: one chunk at a time per worker process (numba's parallel
    loop then uses the worker's threads), so tasks never oversubscribe its cores."""
    from distributed import get_worker

    worker = get_worker()
    with _LOCK:
        res = run_chunk(cfg, spec, seeds, first_run, int(worker.state.nthreads))
    res.worker = str(worker.address)
    return res


@dataclass
class StudyResult:
    """Every row (run order) and the study's costs."""

    rows: list[dict[str, object]]
    wall_s: float  # the whole study, drawing and engine (s)
    engine_s: float  # sum of the chunks' engine wall times (s)
    draw_s: float  # sum of the chunks' draw times (s)
    cpu_s: float  # sum of the chunks' CPU times (s)
    chunks: int
    hosts: list[str]
    workers: list[str]  # Dask workers that ran chunks
    scheduler: str | None


def _bar(total: int, enabled: bool | None, desc: str):
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="run", leave=False, mininterval=0.5)


def run_study(cfg: ScenarioConfig, spec: DrawSpec, seeds: Sequence[int],
              chunk: int = DEFAULT_CHUNK, jobs: int = 2, scheduler: str | None = None,
              progress: bool | None = None,
              log: Callable[[str], None] | None = None,
              stall_s: float = DEFAULT_STALL_S, runs: Sequence[int] | None = None,
              on_chunk: Callable[[ChunkResult], None] | None = None) -> StudyResult:
    """Run every seed (run ``runs[i]``, default i, has seed ``seeds[i]``) in chunks of
    ``chunk`` runs: here, on ``jobs`` numba threads, or on the Dask cluster at ``scheduler``.
    ``on_chunk`` gets each chunk as soon as it is back (the study's CSV appends it). On the
    cluster a chunk whose worker died is submitted once more; chunks that still do not come
    back (a second loss, an error in the chunk, the scheduler gone, no chunk finished for
    ``stall_s`` seconds) end the study with :class:`StudyIncompleteError` once nothing else can
    finish, naming them; every chunk that did finish has been handed to ``on_chunk``.
    Progress bar over runs, moved once per finished chunk."""
    plan = chunks_of(seeds, chunk, runs)
    bar = _bar(len(seeds), progress, f"{cfg.name} monte carlo")
    t0 = time.perf_counter()
    results: dict[int, ChunkResult] = {}

    def done(a: int, res: ChunkResult) -> None:
        results[a] = res
        if on_chunk is not None:
            on_chunk(res)
        if bar is not None:
            bar.update(len(res.rows))

    try:
        if scheduler is None:
            for a, s in plan:
                done(a, run_chunk(cfg, spec, s, a, jobs))
        elif plan:
            _run_dask(cfg, spec, plan, scheduler, done, log, stall_s)
    finally:
        if bar is not None:
            bar.close()
    ordered = [results[a] for a, _ in plan]
    return StudyResult(
        rows=[r for c in ordered for r in c.rows], wall_s=time.perf_counter() - t0,
        engine_s=float(sum(c.wall_s for c in ordered)),
        draw_s=float(sum(c.draw_s for c in ordered)),
        cpu_s=float(sum(c.cpu_s for c in ordered)), chunks=len(plan),
        hosts=sorted({c.host for c in ordered}),
        workers=sorted({c.worker for c in ordered if c.worker}), scheduler=scheduler)


class SchedulerError(RuntimeError):
    """The Dask cluster could not be reached or used (one line for the user)."""


@dataclass
class LostChunk:
    """A chunk the cluster did not give back, and why."""

    first_run: int
    seeds: list[int]
    reason: str

    @property
    def runs(self) -> str:
        last = self.first_run + len(self.seeds) - 1
        return f"{self.first_run}" if last == self.first_run else f"{self.first_run}-{last}"


class StudyIncompleteError(SchedulerError):
    """Chunks of the study did not come back (:func:`run_study`); ``lost`` names them and
    ``finished`` counts the runs that did (already handed to ``on_chunk``)."""

    def __init__(self, message: str, lost: list[LostChunk], finished: int) -> None:
        super().__init__(message)
        self.lost, self.finished = lost, finished


#: how often the Dask loop looks at the cluster while it waits for chunks (s)
POLL_S = 1.0
#: failures of a chunk's worker after which the chunk is given up (Dask's own retries, set by
#: distributed.scheduler.allowed-failures, come before these)
RESUBMITS = 1


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}"[:140] if text else type(exc).__name__


def _probe(address: str) -> None:
    """Fail at once, with :class:`SchedulerError`, when nothing listens at a TCP address
    (Dask would retry a refused connection for its whole connect timeout)."""
    import socket

    from auv_formation.montecarlo.dask_address import check_scheduler_address

    a = check_scheduler_address(address)
    try:
        with socket.create_connection((a.host, a.port), timeout=CONNECT_TIMEOUT_S):
            pass
    except ConnectionRefusedError:
        raise SchedulerError(f"nothing listens at {address} (connection refused): start the "
                             f"scheduler there ('dask scheduler --port {a.port}') or check the "
                             "address") from None
    except OSError as exc:
        raise SchedulerError(f"no Dask scheduler answered at {address} within "
                             f"{CONNECT_TIMEOUT_S:g} s ({exc})") from None


def _quiet_dask_logs() -> None:
    """Dask's client logs every lost worker and reconnection attempt on stderr; the study
    reports what it costs in one line, so only Dask's critical messages are kept."""
    import logging

    for name in ("distributed", "distributed.client", "distributed.comm",
                 "distributed.core", "distributed.batched"):
        logging.getLogger(name).setLevel(logging.CRITICAL)


def _run_dask(cfg: ScenarioConfig, spec: DrawSpec, plan: list[tuple[int, list[int]]],
              address: str, done: Callable[[int, ChunkResult], None],
              log: Callable[[str], None] | None, stall_s: float) -> None:
    try:
        from distributed import Client, wait
    except ImportError:
        raise SchedulerError("--scheduler needs Dask distributed: pip install '.[cluster]'"
                             ) from None
    _probe(address)
    _quiet_dask_logs()
    try:
        client = Client(address, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise SchedulerError(f"no Dask scheduler answered at {address} within "
                             f"{CONNECT_TIMEOUT_S:g} s ({exc})") from None
    except Exception as exc:
        raise SchedulerError(f"Dask could not connect to {address}: {_one_line(exc)}"
                             ) from None
    try:
        try:
            client.wait_for_workers(1, timeout=WORKER_TIMEOUT_S)
        except TimeoutError:
            raise SchedulerError(f"the Dask scheduler at {address} has no worker (waited "
                                 f"{WORKER_TIMEOUT_S:g} s): start one with 'dask worker "
                                 f"{address} --nthreads 1'") from None
        workers = client.scheduler_info().get("workers", {})
        if log is not None:
            log(f"montecarlo: {len(plan)} chunks to the Dask scheduler at {address} "
                f"({len(workers)} workers now)")
        _drive(client, wait, cfg, spec, plan, address, done, log, stall_s)
    finally:
        try:
            client.close(timeout=5)
        except Exception:  # a scheduler that is gone cannot be told goodbye
            pass


def _drive(client, wait, cfg: ScenarioConfig, spec: DrawSpec,
           plan: list[tuple[int, list[int]]], address: str,
           done: Callable[[int, ChunkResult], None], log: Callable[[str], None] | None,
           stall_s: float) -> None:
    """Submit every chunk, hand each one back as it finishes, resubmit a chunk whose worker
    died once, and raise :class:`StudyIncompleteError` for the chunks that never came back."""
    from distributed.client import FutureCancelledError

    def submit(a: int, seeds: list[int]):
        return client.submit(_dask_chunk, cfg, spec, seeds, a, pure=False)

    seeds_of = dict(plan)
    digest = code_digest()
    futures = {submit(a, s): a for a, s in plan}
    failures: dict[int, int] = {}
    lost: list[LostChunk] = []
    finished = 0
    pending = set(futures)
    last_progress = time.monotonic()
    while pending:
        with client.as_current():
            ready, pending = _wait_some(wait, pending, POLL_S)
        if not ready:
            gone = client.status not in ("running", "connecting", "newly-created")
            stalled = time.monotonic() - last_progress > stall_s
            if gone or stalled:
                why = (f"the Dask scheduler at {address} went away" if gone else
                       f"no chunk finished on the cluster at {address} for {stall_s:g} s "
                       "(raise --chunk-timeout or check the workers)")
                lost += [LostChunk(futures[f], seeds_of[futures[f]], why) for f in pending]
                try:
                    client.cancel(list(pending))
                except Exception:
                    pass
                break
            continue
        last_progress = time.monotonic()
        for fut in ready:
            a = futures.pop(fut)
            try:
                res: ChunkResult = fut.result()
            except (FutureCancelledError, Exception) as exc:
                reason = _one_line(exc)
                if client.status != "running":
                    lost.append(LostChunk(a, seeds_of[a], f"the Dask scheduler at {address} "
                                          "went away"))
                    continue
                failures[a] = failures.get(a, 0) + 1
                if _worker_loss(exc) and failures[a] <= RESUBMITS:
                    if log is not None:
                        log(f"montecarlo: runs {LostChunk(a, seeds_of[a], '').runs}: their "
                            f"worker was lost ({reason}); submitting them once more")
                    new = submit(a, seeds_of[a])
                    futures[new] = a
                    pending.add(new)
                else:
                    lost.append(LostChunk(a, seeds_of[a], reason))
                continue
            if res.digest != digest:
                client.cancel(list(pending))
                raise SchedulerError(
                    f"a worker on {res.host} runs different code (source digest "
                    f"{res.digest}, here {digest}): install this same checkout on every "
                    "worker")
            finished += len(res.rows)
            done(a, res)
    if lost:
        lost.sort(key=lambda c: c.first_run)
        runs = sum(len(c.seeds) for c in lost)
        raise StudyIncompleteError(
            f"{len(lost)} chunk(s), {runs} runs, did not come back from the cluster "
            f"(runs {', '.join(c.runs for c in lost[:8])}{', ...' if len(lost) > 8 else ''}: "
            f"{lost[0].reason})", lost, finished)


def _worker_loss(exc: BaseException) -> bool:
    """Whether a chunk failed because its worker went away (worth one more try), not in its
    own code."""
    from distributed.comm.core import CommClosedError
    from distributed.scheduler import KilledWorker

    return isinstance(exc, KilledWorker | CommClosedError | ConnectionError)


def _wait_some(wait, pending: set, timeout_s: float) -> tuple[set, set]:
    """(done, pending) after the first future finishes or ``timeout_s`` passes; every future
    counts as done when they were cancelled (the scheduler connection was lost): each then
    says why when its result is asked for."""
    from distributed.client import FuturesCancelledError

    try:
        done, rest = wait(pending, timeout=timeout_s, return_when="FIRST_COMPLETED")
    except TimeoutError:
        return set(), pending
    except FuturesCancelledError:
        return set(pending), set()
    return set(done), set(rest)
