"""The packages' import arrows run one way: the plant model stands below the control code,
and no module imports one that imports it back."""

from __future__ import annotations

import ast
import subprocess
from pathlib import Path

from tests.conftest import ROOT

PACKAGES = ("plant_sim", "auv_formation", "msgs_adapters")


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports() -> dict[str, set[str]]:
    """Module -> project modules it imports at module level (function-level imports are lazy
    by design and excluded)."""
    modules = {_module_name(p): p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        deps: set[str] = set()
        for node in ast.parse(path.read_text()).body:
            if isinstance(node, ast.ImportFrom) and node.module:
                targets = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                continue
            deps |= {t for t in targets if t in modules and t != name}
        graph[name] = deps
    return graph


def test_plant_sim_imports_nothing_from_the_control_packages() -> None:
    for mod, deps in _imports().items():
        if mod.startswith("plant_sim"):
            assert not {d for d in deps if not d.startswith("plant_sim")}, (mod, deps)


def test_no_import_cycles() -> None:
    graph = _imports()
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for d in graph[m]:
            if state.get(d) == 1:
                raise AssertionError("import cycle: " + " -> ".join([*stack[stack.index(d):], d]))
            if d not in state:
                visit(d)
        stack.pop()
        state[m] = 2

    for m in graph:
        if m not in state:
            visit(m)


def test_the_repository_cites_nothing_outside_itself() -> None:
    """Code, configs and docs cite docs/ and the paper's equation numbers, never a design
    document that is not in the repository."""
    root = Path(__file__).resolve().parents[1]
    files = subprocess.run(["git", "ls-files"], cwd=root, capture_output=True, text=True,
                           check=True).stdout.split()
    banned = ("../" + "shared", "spec " + "§")
    found = [f"{f}: {b}" for f in files if f.endswith((".py", ".md", ".yaml", ".toml", ".txt"))
             for b in banned if b in (root / f).read_text(errors="replace")]
    assert found == []
