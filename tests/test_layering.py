"""The packages' import arrows run one way, down the floors, and no module imports one that
imports it back, counting the imports inside functions too (a lazy import is still an arrow:
it only moves the circle from import time to call time).

Floors, bottom up: the plant model (``plant_sim``) < the numerical core (the kernels and the
data they fill) < the engine (configuration, scenario, the loops that run the core) < the
tools (command lines, ROS nodes, sweeps, studies, reports, compilation ahead of time). The bag
library (``auv_formation.bag``) and the message adapters (``msgs_adapters``) stand apart:
they import nothing of the rest, and only the tools import them.
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

from auv_formation.triggers.registry import ALL_MODES
from plant_sim.jit import KERNEL_MODULES
from tests.conftest import ROOT

PACKAGES = ("plant_sim", "auv_formation", "msgs_adapters")

PLANT, CORE, ENGINE, TOOLS = range(4)
FLOOR_NAMES = ("plant_sim", "core", "engine", "tools")
#: The floor of every module (a package's entry covers its submodules); the first match of the
#: longest prefix wins. A new module needs an entry: the test says which.
FLOORS: dict[str, int] = {
    "plant_sim": PLANT,
    # the numerical core: kernels, their array wrappers, and the data they read and fill
    "auv_formation.sig": CORE,
    "auv_formation.barrier": CORE,
    "auv_formation.controller": CORE,
    "auv_formation.law_gains": CORE,
    "auv_formation.observers": CORE,
    "auv_formation.triggers": CORE,
    "auv_formation.event_controller": CORE,
    "auv_formation.accumulators": CORE,
    "auv_formation.lockstep": CORE,
    "auv_formation.metrics": CORE,
    "auv_formation.result": CORE,
    "auv_formation.crossings": CORE,
    "auv_formation.leader": CORE,
    "auv_formation.initial_state": CORE,
    "auv_formation.theory": CORE,
    "auv_formation.config.parsing": CORE,
    "auv_formation.governor": CORE,
    "auv_formation.governor_plan": CORE,
    "auv_formation.config.thrusters": CORE,
    "auv_formation.thruster_summary": CORE,
    # the engine: a validated configuration turned into a scenario, and the loops over it
    "auv_formation.config": ENGINE,
    "auv_formation.scenario": ENGINE,
    "auv_formation.stepper": ENGINE,
    "auv_formation.engine": ENGINE,
    # the tools
    "auv_formation.compile": TOOLS,
    "auv_formation.compile_stages": TOOLS,
    "auv_formation.cli": TOOLS,
    "auv_formation.cli_args": TOOLS,
    "auv_formation.one_line_parser": TOOLS,
    "auv_formation.bench": TOOLS,
    "auv_formation.budget": TOOLS,
    "auv_formation.config.docs": TOOLS,
    "auv_formation.config.dump": TOOLS,
    "auv_formation.counting": TOOLS,
    "auv_formation.clock_study": TOOLS,
    "auv_formation.outputs": TOOLS,
    "auv_formation.recording": TOOLS,
    "auv_formation.sweep": TOOLS,
    "auv_formation.tables": TOOLS,
    "auv_formation.headline": TOOLS,
    "auv_formation.stress_table": TOOLS,
    "auv_formation.montecarlo": TOOLS,
    "auv_formation.report": TOOLS,
    "auv_formation.ros": TOOLS,
}
#: Package faces that only hand names on, imported lazily (their floor is theirs alone: a
#: module under them is not covered by it).
FACADES: dict[str, int] = {"auv_formation": TOOLS}
#: Packages that import nothing of the others (only the tools import them).
INDEPENDENT = ("auv_formation.bag", "msgs_adapters")


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")}


def _type_checking_only(node: ast.AST) -> bool:
    """``if TYPE_CHECKING:`` (annotations only: no import at run time)."""
    test = getattr(node, "test", None)
    return isinstance(node, ast.If) and (
        (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING")
        or (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"))


def _import_nodes(tree: ast.AST):
    """Every import statement of a module, at any depth (functions, methods, branches), except
    under ``if TYPE_CHECKING:``."""
    stack = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.Import | ast.ImportFrom):
            yield node
        for child in ast.iter_child_nodes(node):
            if not _type_checking_only(child):
                stack.append(child)


def _imports(source: dict[str, str] | None = None) -> dict[str, set[str]]:
    """Module -> project modules it imports anywhere in its code (``source`` replaces some
    modules' text: a check of the check)."""
    modules = _modules()
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        text = (source or {}).get(name, path.read_text())
        deps: set[str] = set()
        for node in _import_nodes(ast.parse(text)):
            if isinstance(node, ast.ImportFrom) and node.module:
                targets = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                continue
            deps |= {t for t in targets if t in modules and t != name}
        graph[name] = deps
    return graph


def _circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every import circle of ``graph``: the strongly connected components with more than one
    module (Tarjan's algorithm), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(out)


def _floor(module: str) -> int | None:
    if module in FACADES:
        return FACADES[module]
    best = max((p for p in FLOORS if module == p or module.startswith(p + ".")), key=len,
               default=None)
    return None if best is None else FLOORS[best]


def _independent(module: str) -> str | None:
    return next((p for p in INDEPENDENT if module == p or module.startswith(p + ".")), None)


def _wrong_arrows(graph: dict[str, set[str]]) -> list[str]:
    """Every arrow that points up a floor, out of an independent package, or into one from
    below the tools."""
    out = []
    for mod, deps in sorted(graph.items()):
        own = _independent(mod)
        if own is None and _floor(mod) is None:
            continue  # test_every_module_has_a_floor names it
        for d in sorted(deps):
            if own is not None:
                if _independent(d) != own:
                    out.append(f"{mod} -> {d}: {own} imports nothing of the rest")
                continue
            if _independent(d) is not None:
                if _floor(mod) != TOOLS:
                    out.append(f"{mod} ({FLOOR_NAMES[_floor(mod)]}) -> {d}: only the tools "
                               f"import {_independent(d)}")
                continue
            if _floor(d) is not None and _floor(d) > _floor(mod):
                out.append(f"{mod} ({FLOOR_NAMES[_floor(mod)]}) -> {d} "
                           f"({FLOOR_NAMES[_floor(d)]}): an arrow up a floor")
    return out


def test_every_module_has_a_floor() -> None:
    missing = [m for m in _modules() if _independent(m) is None and _floor(m) is None]
    assert missing == [], f"give these modules a floor in FLOORS: {missing}"


def test_plant_sim_imports_nothing_from_the_control_packages() -> None:
    for mod, deps in _imports().items():
        if mod.startswith("plant_sim"):
            assert not {d for d in deps if not d.startswith("plant_sim")}, (mod, deps)


def test_no_import_cycles_counting_function_level_imports() -> None:
    assert _circles(_imports()) == []


def test_every_arrow_points_down_a_floor() -> None:
    assert _wrong_arrows(_imports()) == []


def test_a_lazy_import_back_up_is_caught() -> None:
    """The checks see an import inside a function: the engine compiling through the tool
    that runs it (the circle this layering removed) is both a circle and an arrow up."""
    path = ROOT / "auv_formation" / "engine.py"
    text = path.read_text() + ("\n\ndef _lazy() -> None:\n"
                               "    from auv_formation.compile import ensure_compiled\n\n"
                               "    ensure_compiled()\n")
    graph = _imports({"auv_formation.engine": text})
    assert any({"auv_formation.compile", "auv_formation.engine"} <= set(c)
               for c in _circles(graph))
    assert any(a.startswith("auv_formation.engine (engine) -> auv_formation.compile")
               for a in _wrong_arrows(graph))
    hidden = text + "\nif TYPE_CHECKING:\n    from auv_formation.cli import main\n"
    assert "auv_formation.cli" not in _imports({"auv_formation.engine": hidden})[
        "auv_formation.engine"]  # an annotation-only import is no arrow


def _constants_imported(path: Path) -> dict[str, set[str]]:
    """Module -> ALL_CAPS names a file imports from it (at any depth)."""
    out: dict[str, set[str]] = {}
    for node in _import_nodes(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            caps = {a.name for a in node.names if re.fullmatch(r"[A-Z][A-Z0-9_]*", a.name)}
            if caps:
                out.setdefault(node.module, set()).update(caps)
    return out


def test_kernel_modules_take_constants_only_from_kernel_modules() -> None:
    """A kernel compiles the constants it reads (mode codes, index tables, observer kinds)
    into its code, and the compiled cache is keyed on :data:`plant_sim.jit.KERNEL_MODULES`'
    sources only: a constant taken from any other module could change under a stale cache."""
    modules = _modules()
    kernel_files = {m: p for m, p in modules.items()
                    if str(p.relative_to(ROOT)) in KERNEL_MODULES}
    listed = set(KERNEL_MODULES)
    bad = []
    for mod, path in sorted(kernel_files.items()):
        for src, names in _constants_imported(path).items():
            if src in modules and str(modules[src].relative_to(ROOT)) not in listed:
                bad.append(f"{mod} takes {sorted(names)} from {src}")
    assert bad == []


def _docstring_nodes(tree: ast.AST) -> set[int]:
    ids = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                    and isinstance(body[0].value.value, str):
                ids.add(id(body[0].value))
    return ids


_NAMES = "|".join(ALL_MODES)
_MODE_LIST = re.compile(rf"\b({_NAMES})\b\s*[,/|]\s*\b({_NAMES})\b")


def _mode_name_copies(text: str, where: str) -> list[str]:
    """Where a file lists two or more trigger mode names: in a tuple, list, set, dict's keys
    or ``Literal[...]``, or as a comma-separated list inside a string (docstrings excepted:
    they may name the rules they describe)."""
    tree = ast.parse(text)
    docs = _docstring_nodes(tree)
    found = []
    for node in ast.walk(tree):
        items = (node.elts if isinstance(node, ast.Tuple | ast.List | ast.Set)
                 else node.keys if isinstance(node, ast.Dict) else None)
        if items is not None:
            names = {e.value for e in items if isinstance(e, ast.Constant)
                     and isinstance(e.value, str) and e.value in ALL_MODES}
            if len(names) >= 2:
                found.append(f"{where}:{node.lineno}: {sorted(names)}")
        if isinstance(node, ast.Constant) and isinstance(node.value, str) \
                and id(node) not in docs and _MODE_LIST.search(node.value):
            found.append(f"{where}:{node.lineno}: {node.value[:60]!r}")
    return found


def test_the_mode_names_are_listed_only_in_the_registry() -> None:
    """``auv_formation/triggers/registry.py`` is the one list of trigger modes: the
    configuration, the command line and the sweep read it (a second list would go stale when
    a rule is added)."""
    registry = ROOT / "auv_formation" / "triggers" / "registry.py"
    files = [p for pkg in (*PACKAGES, "scripts") for p in (ROOT / pkg).rglob("*.py")]
    assert registry in files
    found = [f for p in files if p != registry
             for f in _mode_name_copies(p.read_text(), str(p.relative_to(ROOT)))]
    assert found == []
    # the check sees the copies the registry replaced (config's Literal, cli's choices, the
    # sweep's markers and help), and lets a docstring or one name alone pass
    copies = ('mode: Literal["switching", "time"] = "switching"\n'
              'p.add_argument("--trigger", choices=("vector", "integral"))\n'
              'MARKERS = {"fixed": "s", "dynamic": "v"}\n'
              'HELP = "default: relative, lyapunov"\n')
    assert len(_mode_name_copies(copies, "x")) == 4
    assert _mode_name_copies('"""switching, time"""\nif m == "time":\n    pass\n', "x") == []


def test_the_command_line_reads_the_registry_without_loading_the_kernels() -> None:
    """The trigger package's ``__init__`` stays light: building the command line (which
    lists the modes) imports neither numba nor a kernel module."""
    code = ("import sys; import auv_formation.cli as c; c.build_parser(); "
            "import auv_formation.triggers; "
            "print(sorted(m for m in sys.modules if m == 'numba' or m.startswith("
            "('auv_formation.triggers.channel', 'auv_formation.triggers.dispatch', "
            "'plant_sim.jit'))))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, timeout=120, check=True).stdout
    assert out.strip() == "[]"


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
