"""One job per file (issue 20): package facades only hand names on, a package file over
:data:`LIMIT` lines says at its top why it is one file, an equation is written once, and the
compile helpers export nothing that nobody uses.

All static (the source text and the import system): no run, no ROS.
"""

from __future__ import annotations

import ast
import importlib
import re
import subprocess
from pathlib import Path

import pytest

from tests.conftest import ROOT

#: Lines above which a package module must give the reason it is one file: about 400 (a
#: file a docstring paragraph over it need not split).
LIMIT = 420
#: The marker of that reason, in the module's docstring.
REASON = "One file:"
#: Files being split in other work (none left: the nodes were split by timing policy, the
#: thrusters' numba-free layout went to plant_sim/thruster_layout.py).
SPLIT_ELSEWHERE: frozenset[str] = frozenset()
#: Package ``__init__`` files that are facades: a docstring, imports, ``__all__``; no code.
FACADES = ("auv_formation/montecarlo/__init__.py", "auv_formation/sweep/__init__.py")


def _tracked_modules() -> list[Path]:
    files = subprocess.run(["git", "ls-files", "auv_formation", "plant_sim", "msgs_adapters"],
                           cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    return [ROOT / f for f in files if f.endswith(".py") and (ROOT / f).exists()]


def _defined(tree: ast.Module) -> list[str]:
    """What a module does beyond a docstring, imports and ``__all__``."""
    out = []
    for i, node in enumerate(tree.body):
        if i == 0 and isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant):
            continue
        if isinstance(node, ast.Import | ast.ImportFrom):
            continue
        if isinstance(node, ast.Assign) and [getattr(t, "id", None) for t in node.targets] \
                == ["__all__"]:
            continue
        out.append(f"line {node.lineno}: {type(node).__name__}")
    return out


@pytest.mark.parametrize("path", FACADES)
def test_a_package_facade_only_hands_names_on(path: str) -> None:
    tree = ast.parse((ROOT / path).read_text())
    assert _defined(tree) == [], f"{path} does work beyond re-exporting"
    module = importlib.import_module(path.removesuffix("/__init__.py").replace("/", "."))
    exported = module.__all__
    for name in exported:  # each name is the object of the submodule that defines it
        obj = getattr(module, name)
        home = getattr(obj, "__module__", None)
        if home is not None and not isinstance(obj, tuple | int | str | float):
            assert home.startswith(module.__name__ + "."), (name, home)


def test_the_check_of_a_facade_sees_code() -> None:
    code = '"""doc."""\nfrom x import y\n__all__ = ["y"]\n\ndef run():\n    pass\n'
    assert _defined(ast.parse(code)) == ["line 5: FunctionDef"]
    assert _defined(ast.parse('"""doc."""\nfrom x import y\n__all__ = ["y"]\n')) == []


def test_the_montecarlo_run_is_its_own_module() -> None:
    import auv_formation.montecarlo as mc
    from auv_formation.montecarlo import reproduce, run

    assert mc.montecarlo is run.montecarlo and mc.MonteCarloOutput is run.MonteCarloOutput
    assert mc.reproduce_command is reproduce.reproduce_command
    assert mc.draw_flags is reproduce.draw_flags


def test_a_long_package_file_says_why_it_is_one_file() -> None:
    """A file over :data:`LIMIT` lines holds several jobs unless its docstring's
    ``One file:`` paragraph says why not (a kernel module whose split would change what numba
    compiles together, ...)."""
    long = []
    for p in _tracked_modules():
        rel = str(p.relative_to(ROOT))
        n = len(p.read_text().splitlines())
        if n <= LIMIT or rel in SPLIT_ELSEWHERE:
            continue
        doc = ast.get_docstring(ast.parse(p.read_text())) or ""
        if REASON not in doc:
            long.append(f"{rel} ({n} lines)")
    assert long == [], f"split these, or say at their top ({REASON!r}) why not: {long}"


def test_the_governors_equations_are_written_once() -> None:
    """The quintic of the reference governor is written in one docstring; the other module
    points to it."""
    quintic = re.compile(r"p0\(s\)\s*=\s*1\s*-\s*10 s\^3")
    kernel = (ROOT / "auv_formation" / "governor.py").read_text()
    plan = (ROOT / "auv_formation" / "governor_plan.py").read_text()
    assert [bool(quintic.search(t)) for t in (kernel, plan)] == [False, True]
    assert "auv_formation.governor_plan" in ast.get_docstring(ast.parse(kernel))


def test_every_name_the_compile_helpers_export_is_used() -> None:
    """``plant_sim/jit.py`` exports nothing dead: each name of its ``__all__`` is used by
    another module of the project or its tests and scripts."""
    import plant_sim.jit as jit

    files = subprocess.run(["git", "ls-files", "*.py"], cwd=ROOT, capture_output=True,
                           text=True, check=True).stdout.split()
    others = "\n".join((ROOT / f).read_text() for f in files
                       if f != "plant_sim/jit.py" and (ROOT / f).exists())
    unused = [n for n in jit.__all__ if not re.search(rf"\b{n}\b", others)]
    assert unused == []
