"""Compile mechanics of :mod:`plant_sim.jit`: the inliner's shared scope copies leave the
generated code as it is and switch themselves off on a numba they were not checked on; the
serial twin of a parallel kernel and the one-follower run compile what they should."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import ROOT

# A kernel with nested inline helpers of several blocks each (the plant's RK4 stages, the
# model's forces, the disturbance), compiled alone in a new process with an empty cache;
# prints whether the patch is on, its LLVM IR and assembly (digests) and its result (bytes).
_COMPILE_RK4 = r"""
import hashlib, json
import numpy as np
from auv_formation.config import load_config
from auv_formation.scenario import build_scenario
from plant_sim import jit
from plant_sim.integrate import _rk4_rows, rk4_step

sc = build_scenario(load_config("config/paper.yaml"))
rng = np.random.default_rng(3)
eta, sigma = rng.normal(0, 0.3, (4, 5)), rng.normal(0, 0.3, (4, 5))
tau = rng.normal(0, 5.0, (4, 5))
e, s = rk4_step(sc.params, 1.25, eta, sigma, tau, sc.disturbance, 0.01, 2)
(sig,) = _rk4_rows.signatures
digest = lambda t: hashlib.sha256(t.encode()).hexdigest()
print(json.dumps({"shared": jit.SCOPE_COPIES_SHARED,
                  "llvm": digest(_rk4_rows.inspect_llvm(sig)),
                  "asm": digest(_rk4_rows.inspect_asm(sig)),
                  "result": np.concatenate([e, s]).tobytes().hex()}))
"""


def _fresh(code: str, tmp: Path, **env: str) -> dict:
    """Run ``code`` (saved in ``tmp``) in a new interpreter with an empty numba cache; its last
    stdout line is JSON."""
    tmp.mkdir(parents=True, exist_ok=True)
    script = tmp / "snippet.py"  # a file, so that inspect.getsource finds its functions
    script.write_text(code)
    e = {**os.environ, "NUMBA_CACHE_DIR": str(tmp / "cache"), "PYTHONPATH": str(ROOT), **env}
    e.pop("NUMBA_DISABLE_JIT", None)
    out = subprocess.run([sys.executable, str(script)], cwd=ROOT, env=e, capture_output=True,
                         text=True, timeout=1200, check=False)
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.timeout(1500)
def test_shared_scope_copies_generate_the_same_code(tmp_path: Path) -> None:
    """The plant's RK4 kernel compiled with the inliner's scope copies shared and with numba
    as it is: the same LLVM IR, the same machine code, the same numbers (bit for bit). (The
    pinned presets of tests/test_engine.py are also computed by kernels compiled with it.)"""
    on = _fresh(_COMPILE_RK4, tmp_path / "on")
    off = _fresh(_COMPILE_RK4, tmp_path / "off", AUV_FORMATION_NUMBA_SCOPE_COPIES="copy")
    assert on["shared"] is True and off["shared"] is False
    assert on["llvm"] == off["llvm"]
    assert on["asm"] == off["asm"]
    assert on["result"] == off["result"]


# Inlines a helper of several blocks and records, for each inline_ir call, how many distinct
# scope objects the callee's returned copy has over its blocks.
_COUNT_SCOPES = r"""
import json
import numba
from numba.core.inline_closurecall import InlineWorker
from plant_sim import jit

scopes = []
patched = InlineWorker.inline_ir

def counting(self, *args, **kwargs):
    out = patched(self, *args, **kwargs)
    scopes.append((len(out[0].blocks), len({id(b.scope) for b in out[0].blocks.values()})))
    return out

InlineWorker.inline_ir = counting

@numba.njit(inline="always")  # not cached: the source is a string
def helper(x):
    y = 0.0
    for i in range(3):
        if x > i:
            y += x
        else:
            y -= 1.0
    return y

@numba.njit
def caller(x):
    return helper(x) + helper(x + 1.0)

print(json.dumps({"shared": jit.SCOPE_COPIES_SHARED, "value": caller(1.5), "scopes": scopes}))
"""


def test_an_inlined_helper_copy_has_one_scope(tmp_path: Path) -> None:
    """With the patch, each copy of an inlined helper has one scope for all its blocks, as
    every numba function has (without it, one per block: the compile-time cost it removes)."""
    out = _fresh(_COUNT_SCOPES, tmp_path)
    assert out["shared"] is True
    assert out["value"] == pytest.approx((1.5 * 2 - 1.0) + (2.5 * 3))
    assert len(out["scopes"]) == 2  # two calls of the helper inlined
    assert all(blocks > 1 and n == 1 for blocks, n in out["scopes"]), out["scopes"]


_OTHER_INLINER = r"""
import json
import numba
from numba.core import ir
from numba.core.inline_closurecall import InlineWorker

original = InlineWorker.inline_ir

def inline_ir(self, *args, **kwargs):  # another numba's inliner: other source
    return original(self, *args, **kwargs)

InlineWorker.inline_ir = inline_ir
from plant_sim import jit

@numba.njit(inline="always")  # not cached: the source is a string
def helper(x):
    return x * 2.0 if x > 0 else -x

@numba.njit
def caller(x):
    return helper(x) + 1.0

print(json.dumps({"shared": jit.SCOPE_COPIES_SHARED, "value": caller(2.0),
                  "scope_deepcopy": "__deepcopy__" in vars(ir.Scope),
                  "inliner_kept": InlineWorker.inline_ir is inline_ir}))
"""


def test_the_patch_stays_off_on_another_inliner(tmp_path: Path) -> None:
    """A numba whose inliner's source is not the one checked gets no patch at all: numba is
    left as it is and kernels still compile and run."""
    out = _fresh(_OTHER_INLINER, tmp_path)
    assert out == {"shared": False, "value": 5.0, "scope_deepcopy": False,
                   "inliner_kept": True}


def test_inliner_as_expected_checks_version_source_and_scope() -> None:
    import inspect

    import numba
    from numba.core.inline_closurecall import InlineWorker

    from plant_sim import jit

    inline_ir = InlineWorker.inline_ir
    original = getattr(inline_ir, "_numba_inline_ir", inline_ir)  # numba's own
    source = inspect.getsource(original)

    class Plain:
        pass

    class OwnCopy:
        def __deepcopy__(self, memo):  # pragma: no cover - never called
            return self

    version = numba.__version__
    assert jit.inliner_as_expected(version, source, Plain)
    assert not jit.inliner_as_expected("0.59.1", source, Plain)
    assert not jit.inliner_as_expected("1.0.0", source, Plain)
    assert not jit.inliner_as_expected(version, source, OwnCopy)
    for st in jit._INLINER_STATEMENTS:
        assert not jit.inliner_as_expected(version, source.replace(st, "pass"), Plain), st


def test_serial_twin_is_its_own_kernel_with_the_same_source() -> None:
    from auv_formation.lockstep import run_steps
    from plant_sim.jit import jit_enabled, serial_twin

    twin = serial_twin(run_steps)
    if not jit_enabled():
        pytest.skip("no kernels without the JIT")
    assert twin is not run_steps
    assert twin.py_func.__code__.co_code == run_steps.py_func.__code__.co_code
    assert twin.py_func.__qualname__ == "run_steps_serial"
    assert run_steps.targetoptions.get("parallel") and not twin.targetoptions.get("parallel")


def test_one_follower_and_two_followers_share_one_compiled_loop() -> None:
    """A one-follower run passes writable arrays like any other: the engine's loop has one
    compiled version for both (a read-only broadcast view was another type, and a second
    compile of the whole loop)."""
    from auv_formation.engine import simulate
    from auv_formation.lockstep import run_steps
    from plant_sim.jit import jit_enabled, serial_twin
    from tests.conftest import paper_config

    if not jit_enabled():
        pytest.skip("no kernels without the JIT")
    one = paper_config("simulation.duration=0.03", "followers=[{name: a, offset: [0, 2, 0, 0, "
                       "0], kappa1: 2.0, kappa2: 2.0, initial_error: [0.1, 0.1, 0.1, 0.01, "
                       "0.01]}]")
    two = paper_config("simulation.duration=0.03")
    r1, r2 = simulate(one, progress=False), simulate(two, progress=False)
    assert np.isfinite(r1.signals["e1"]).all() and np.isfinite(r2.signals["e1"]).all()
    assert len(serial_twin(run_steps).signatures) == 1


def test_a_plant_passes_one_array_type_whatever_its_noise_input() -> None:
    """The plant's measurement kernel has one compiled version for a Plant without noise, with
    one standard deviation per axis (5,) and with one per vehicle (N, 5), for one vehicle or
    two (a broadcast view is read-only, another type for numba, and another compile)."""
    from auv_formation.scenario import build_scenario
    from plant_sim.jit import jit_enabled
    from plant_sim.plant import Plant, measure_rows
    from tests.conftest import paper_config

    if not jit_enabled():
        pytest.skip("no kernels without the JIT")
    sc = build_scenario(paper_config())
    for n in (1, 2):
        for std in (None, np.full(5, 0.01), np.full((n, 5), 0.01)):
            plant = Plant(sc.params, sc.eta0[:n], sc.sigma0[:n], sc.disturbance, sc.dt,
                          noise_std=std, noise_seed=sc.noise_seed[:n])
            assert np.isfinite(plant.measured()).all()
    assert len(measure_rows.signatures) == 1, measure_rows.signatures


def test_row_and_unowned_are_the_views_numba_makes() -> None:
    """``row(a, i)`` reads and writes what ``a[i]`` does (also nested, and on a strided array,
    typed as numba types ``a[i]``); ``unowned(a)`` is ``a``."""
    import numba

    from plant_sim.jit import row, unowned

    @numba.njit
    def bump(v: np.ndarray, by: float) -> float:
        s = 0.0
        for j in range(v.shape[0]):
            v[j] += by
            s += v[j]
        return s

    @numba.njit
    def through_views(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
        t = 0.0
        for i in range(a.shape[0]):
            t += bump(row(a, i), 1.0 + i)
            t += bump(row(row(b, i), 1), 10.0)
            t += bump(row(c, i), 0.5)
        return t + bump(unowned(a[0]), 0.0)

    a, b = np.arange(10.0).reshape(2, 5), np.zeros((2, 3, 5))
    c = np.arange(24.0).reshape(2, 12)[:, ::3]  # not contiguous: numba's 'A' layout
    a2, b2, c2 = a.copy(), b.copy(), c.copy()
    for i in range(2):
        a2[i] += 1.0 + i
        b2[i, 1] += 10.0
        c2[i] += 0.5
    total = through_views(a, b, c)
    assert np.array_equal(a, a2) and np.array_equal(b, b2) and np.array_equal(c, c2)
    assert total == a2.sum() + b2.sum() + c2.sum() + a2[0].sum()
    (sig,) = through_views.signatures
    assert sig[2].layout == "A"


def test_row_and_unowned_are_plain_python_without_the_jit() -> None:
    code = ("import numpy as np; from plant_sim import jit; a = np.zeros((2, 5)); "
            "v = jit.row(a, 1); v[2] = 3.0; print(a[1, 2], jit.unowned(a) is a, "
            "jit.row is jit._row_python)")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, check=True, env={**os.environ, "NUMBA_DISABLE_JIT": "1"})
    assert out.stdout.split() == ["3.0", "True", "True"]
