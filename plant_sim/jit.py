"""How every numerical kernel of the project is compiled: one decorator, one cache.

Kernels are ordinary Python functions decorated with :func:`kernel` (numba ``njit`` with
``cache=True``, ``error_model="numpy"`` so that a division by zero gives inf/NaN as numpy does,
and no ``fastmath``: the theory's inequalities are tested at tolerances it would change). The
same source runs as plain Python with ``NUMBA_DISABLE_JIT=1`` (debugging, coverage, mutation
testing).

numba's on-disk cache is keyed on the file of the function it compiles, not on the files of
the kernels it calls, so an edited callee could leave a stale caller in the cache. The cache
directory is therefore named after a digest of every kernel module's source
(:data:`KERNEL_MODULES`): any change to any of them compiles afresh into a new directory. Set
``NUMBA_CACHE_DIR`` to override the location.

Compile time (the first run after an install waits for it): numba copies an inlined helper's
IR block by block, and each block's copy carries a copy of the helper's whole variable scope,
so inlining a helper of B blocks and V variables copies B x V variables, of which the inliner
uses one scope's worth. :func:`_share_scope_copies` makes the blocks of one copy share one
scope copy, as the blocks of any numba function do; the generated code is the same (LLVM IR
and machine code compared in ``tests/test_jit.py``). Measured (CPU seconds, empty cache, one
process, load 7-10 on 2 cores): the plant's kernels 13.5 -> 11.3 s, one follower's 9.3 ->
6.7 s, the loops unchanged. It is installed only on the numba versions it was checked on
(:data:`CHECKED_NUMBA`: 0.68) and only while numba's inliner has the source it expects
(:func:`inliner_as_expected`); elsewhere numba is left as it is and compiles take their old
time. A :func:`parallel_kernel` also has a serial twin (:func:`serial_twin`) for callers with
one unit of work, which compiles in a third of the CPU time (engine loop 5.8 s against 16.9 s
for the parallel one).
"""

from __future__ import annotations

import copy
import hashlib
import inspect
import os
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import numba

__all__ = ["KERNEL_MODULES", "inline_kernel", "jit_enabled", "kernel", "parallel_kernel",
           "prange", "row", "serial_twin", "swapped", "unowned"]

_ROOT = Path(__file__).resolve().parents[1]

#: Every module that defines kernels, or constants the kernels compile in (the observer kinds,
#: the trigger codes and layout), as paths relative to the project root.
#: ``tests/test_lockstep.py`` checks that no other module uses :func:`kernel`,
#: ``tests/test_layering.py`` that no kernel module takes a constant from elsewhere.
KERNEL_MODULES: tuple[str, ...] = (
    "plant_sim/jit.py",
    "plant_sim/params.py",
    "plant_sim/model.py",
    "plant_sim/disturbance.py",
    "plant_sim/integrate.py",
    "plant_sim/counter_rng.py",
    "plant_sim/link.py",
    "plant_sim/noise.py",
    "plant_sim/thruster_layout.py",
    "plant_sim/thrusters.py",
    "plant_sim/plant.py",
    "auv_formation/sig.py",
    "auv_formation/observers/kinds.py",
    "auv_formation/observers/rsdaso.py",
    "auv_formation/observers/levant.py",
    "auv_formation/observers/dispatch.py",
    "auv_formation/barrier.py",
    "auv_formation/controller.py",
    "auv_formation/governor.py",
    "auv_formation/triggers/registry.py",
    "auv_formation/triggers/layout.py",
    "auv_formation/triggers/filter.py",
    "auv_formation/triggers/channel.py",
    "auv_formation/triggers/message.py",
    "auv_formation/triggers/dispatch.py",
    "auv_formation/event_controller.py",
    "auv_formation/accumulators.py",
    "auv_formation/lockstep.py",
)


def _digest() -> str:
    h = hashlib.sha256(numba.__version__.encode())
    for rel in KERNEL_MODULES:
        p = _ROOT / rel
        h.update(rel.encode())
        h.update(p.read_bytes() if p.exists() else b"-")
    return h.hexdigest()[:16]


#: Cache directories of other sources (older versions, other checkouts) unused for this long
#: are removed when a new one is created (s).
PRUNE_AFTER_S = 14 * 86400


def _use_cache_dir() -> None:
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "auv-formation"
    here = base / f"numba-{_digest()}"
    if not here.exists() and base.is_dir():
        import shutil
        import time

        for old in base.glob("numba-*"):
            try:
                if time.time() - old.stat().st_mtime > PRUNE_AFTER_S:
                    shutil.rmtree(old, ignore_errors=True)
            except OSError:
                pass
    numba.config.CACHE_DIR = str(here)


if not os.environ.get("NUMBA_CACHE_DIR"):
    _use_cache_dir()


def jit_enabled() -> bool:
    """False when ``NUMBA_DISABLE_JIT=1``: kernels then run as plain Python."""
    return not numba.config.DISABLE_JIT


F = TypeVar("F", bound=Callable[..., Any])


def kernel(fn: F) -> F:
    """Compile ``fn`` with numba (cached on disk, numpy's floating-point error model)."""
    return numba.njit(cache=True, error_model="numpy")(fn)


def inline_kernel(fn: F) -> F:
    """:func:`kernel` for a small helper of a hot loop, inlined into its callers (numba IR):
    numba does not inline across separately compiled functions, and a call that passes array
    views costs more than the helper's arithmetic."""
    return numba.njit(cache=True, error_model="numpy", inline="always")(fn)


def parallel_kernel(fn: F) -> F:
    """:func:`kernel` with ``parallel=True``: ``prange`` loops run on every core. Its serial
    twin (same source, ``prange`` as ``range``) is :func:`serial_twin` of the result."""
    par = numba.njit(cache=True, error_model="numpy", parallel=True)(fn)
    par._serial_twin = kernel(_renamed(fn, f"{fn.__name__}_serial"))
    return par


def serial_twin(par: Callable[..., Any]) -> Callable[..., Any]:
    """The serial version of the :func:`parallel_kernel` ``par``: the same source compiled
    without ``parallel=True``, for a caller with one unit of work (one scenario) to which the
    parallel version brings nothing. It gives the same numbers (each ``prange`` iteration is
    independent) and compiles in about a third of the time: the parallel version outlines the
    loop body into a separate function and compiles it, with everything inlined, once more."""
    return par._serial_twin  # type: ignore[attr-defined]


def _renamed(fn: Callable[..., Any], name: str) -> Callable[..., Any]:
    """A copy of the function ``fn`` under another name: numba caches a function under its
    qualified name (one index per name), so a twin with other compile flags needs its own."""
    code = fn.__code__.replace(co_name=name, co_qualname=name)
    twin = types.FunctionType(code, fn.__globals__, name, fn.__defaults__, fn.__closure__)
    twin.__qualname__ = name
    twin.__module__ = fn.__module__
    twin.__doc__ = fn.__doc__
    twin.__annotations__ = dict(getattr(fn, "__annotations__", {}))
    return twin


def swapped(k: Callable[..., Any], name: str, **callees: Any) -> Callable[..., Any]:
    """A kernel compiled from the source of the kernel ``k`` (same decorator) under ``name``,
    with the kernels it calls by the names in ``callees`` replaced by those given: a twin
    for callers that never reach some branches (e.g. a run without thrusters), which does
    not compile what those branches call. The twin runs the same operations in the same
    order wherever its callers go (a replacement must do what the original does on every
    path they reach); numba compiles each twin only when it is first called. Made at the end
    of ``k``'s module: the twin sees that module's names as they are then."""
    py = getattr(k, "py_func", k)
    for n in callees:
        if n not in py.__code__.co_names:
            raise ValueError(f"{py.__name__} does not call {n!r}")
    glob = dict(py.__globals__)
    glob.update(callees)
    code = py.__code__.replace(co_name=name, co_qualname=name)
    fn = types.FunctionType(code, glob, name, py.__defaults__, py.__closure__)
    fn.__qualname__ = name
    fn.__module__ = py.__module__
    fn.__doc__ = py.__doc__
    fn.__annotations__ = dict(getattr(py, "__annotations__", {}))
    opts = getattr(k, "targetoptions", {})
    if hasattr(k, "_serial_twin"):  # a parallel_kernel (also without the JIT)
        return parallel_kernel(fn)
    if opts.get("inline") == "always":
        return inline_kernel(fn)
    return kernel(fn)


prange = numba.prange


# ------------------------------------------------------------------ views without a reference

def _row_intrinsic() -> Callable[..., Any]:
    from numba.core import cgutils, types
    from numba.extending import intrinsic
    from numba.np.arrayobj import make_array, populate_array

    @intrinsic
    def row_view(typingctx: Any, a: Any, i: Any) -> Any:
        if not (isinstance(a, types.Array) and a.ndim >= 2 and isinstance(i, types.Integer)):
            return None
        # the type numba gives a[i] itself, so a callee compiles for the same signature
        out_t = a.copy(ndim=a.ndim - 1, layout="C" if a.layout == "C" else "A")

        def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
            arr = make_array(sig.args[0])(context, builder, args[0])
            idx = context.cast(builder, args[1], sig.args[1], types.intp)
            shape = cgutils.unpack_tuple(builder, arr.shape)
            strides = cgutils.unpack_tuple(builder, arr.strides)
            byte = cgutils.voidptr_t
            start = builder.gep(builder.bitcast(arr.data, byte),
                                [builder.mul(idx, strides[0])])
            view = make_array(sig.return_type)(context, builder)
            populate_array(view, data=builder.bitcast(start, arr.data.type),
                           shape=shape[1:], strides=strides[1:], itemsize=arr.itemsize,
                           meminfo=None, parent=None)
            return view._getvalue()

        return out_t(a, i), codegen

    @intrinsic
    def unowned_view(typingctx: Any, a: Any) -> Any:
        if not isinstance(a, types.Array):
            return None

        def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
            arr = make_array(sig.args[0])(context, builder, args[0])
            view = make_array(sig.return_type)(context, builder)
            populate_array(view, data=arr.data, shape=arr.shape, strides=arr.strides,
                           itemsize=arr.itemsize, meminfo=None, parent=None)
            return view._getvalue()

        return a(a), codegen

    return row_view, unowned_view


def _row_python(a: Any, i: int) -> Any:
    return a[i]


def _unowned_python(a: Any) -> Any:
    return a


#: ``row(a, i)`` is ``a[i]`` (a view of row ``i`` of an array of two or more axes) without a
#: reference count: numba gives the view it makes for ``a[i]`` a reference to ``a``'s memory
#: (an atomic increment, and a decrement when the view dies) and, when the view is passed to
#: another compiled kernel, cannot prune the pair (~138 per follower-step in the batch engine,
#: 23-36 % of its CPU in two profiles: docs/performance.md). This view has no owner (a null
#: meminfo, which numba's NRT_incref/NRT_decref skip), so it must not outlive ``a``: only for a
#: row passed down to a kernel while ``a`` is an argument of the caller or alive across its
#: loop, never returned, stored or handed to Python. With ``NUMBA_DISABLE_JIT=1`` it is ``a[i]``.
#: ``unowned(a)`` is ``a`` itself (the same memory) without a reference count, under the same
#: rule; for a whole array passed to a kernel in a hot loop.
row: Callable[..., Any]
unowned: Callable[..., Any]
row, unowned = _row_intrinsic() if not numba.config.DISABLE_JIT else (_row_python,
                                                                      _unowned_python)


# ----------------------------------------------------------------------------- compile time

#: Scope copies made inside the innermost running ``InlineWorker.inline_ir`` (id -> (the
#: original, its copy)); empty outside it.
_SCOPE_COPIES: list[dict[int, tuple[Any, Any]]] = []
#: numba versions (major.minor) on which :func:`_share_scope_copies` was checked to leave the
#: generated code as it is (``tests/test_jit.py``); on any other it is not installed.
CHECKED_NUMBA: tuple[str, ...] = ("0.68",)
#: Statements of numba's ``inline_ir`` the patch relies on: the helper's IR is copied block by
#: block, only the first block's scope (all copies are equal) is renamed into the caller's,
#: and every inlined block is pointed at the caller's scope at the end.
_INLINER_STATEMENTS: tuple[str, ...] = (
    "new_block = copy.deepcopy(the_ir.blocks[block_label])",
    "callee_scopes = _get_all_scopes(callee_blocks)",
    "assert (len(callee_scopes) == 1)",
    "callee_scope = callee_scopes[0]",
    "block.scope = scope",
)


def inliner_as_expected(version: str, source: str, scope_cls: type) -> bool:
    """Whether numba's inliner is the one :func:`_share_scope_copies` was written for:
    ``version`` (numba's) in :data:`CHECKED_NUMBA`, ``source`` (of ``InlineWorker.inline_ir``)
    holding every statement of :data:`_INLINER_STATEMENTS`, and ``scope_cls`` (``ir.Scope``)
    without a ``__deepcopy__`` of its own."""
    return (".".join(version.split(".")[:2]) in CHECKED_NUMBA
            and all(st in source for st in _INLINER_STATEMENTS)
            and "__deepcopy__" not in vars(scope_cls))


def _share_scope_copies() -> bool:
    """Within one ``InlineWorker.inline_ir`` call (numba's IR inliner, which copies the helper's
    IR block by block with ``copy.deepcopy``) copy each scope once and give that copy to every
    block that refers to it, instead of one scope copy (with every variable) per block. numba
    keeps one scope per function, shared by its blocks; the inliner renames the variables of
    the first block's scope copy into the caller's scope (the copies are equal and it keeps
    one) and points every block at the caller's scope, so the other copies were never used.
    Installed only where :func:`inliner_as_expected`; returns whether it is installed."""
    from numba.core import ir
    from numba.core.inline_closurecall import InlineWorker

    if getattr(InlineWorker.inline_ir, "_shares_scope_copies", False):
        return True
    try:
        source = inspect.getsource(InlineWorker.inline_ir)
    except (OSError, TypeError):
        return False
    if not inliner_as_expected(numba.__version__, source, ir.Scope):
        return False
    original = InlineWorker.inline_ir

    def inline_ir(self, *args: Any, **kwargs: Any) -> Any:
        _SCOPE_COPIES.append({})
        try:
            return original(self, *args, **kwargs)
        finally:
            _SCOPE_COPIES.pop()

    def scope_deepcopy(self, memo: dict[int, Any]) -> Any:
        made = _SCOPE_COPIES[-1] if _SCOPE_COPIES else None
        if made is not None:
            hit = made.get(id(self))
            if hit is not None and hit[0] is self:
                memo[id(self)] = hit[1]
                return hit[1]
        new = object.__new__(type(self))  # what copy.deepcopy does for a plain object
        memo[id(self)] = new  # before the variables, which refer back to their scope
        new.__dict__.update(copy.deepcopy(self.__dict__, memo))
        if made is not None:
            made[id(self)] = (self, new)
        return new

    inline_ir._shares_scope_copies = True  # type: ignore[attr-defined]
    inline_ir._numba_inline_ir = original  # type: ignore[attr-defined]
    InlineWorker.inline_ir = inline_ir
    ir.Scope.__deepcopy__ = scope_deepcopy
    return True


#: Whether :func:`_share_scope_copies` is installed. ``AUV_FORMATION_NUMBA_SCOPE_COPIES=copy``
#: leaves numba as it is (to measure the difference); it is also left out on a numba whose
#: inliner is not the one checked (:func:`inliner_as_expected`), where compiles take their
#: old time.
SCOPE_COPIES_SHARED = os.environ.get("AUV_FORMATION_NUMBA_SCOPE_COPIES") != "copy" and \
    _share_scope_copies()
