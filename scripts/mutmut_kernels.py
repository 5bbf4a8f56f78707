"""mutmut, with the project's numba kernels mutable (docs/mutation.md). Used by scripts/mutation.

mutmut 3 gives no mutant to a decorated function (other than ``@staticmethod`` /
``@classmethod``): decorators run when the function is defined and may register or cache it.
Every equation of this project is a function decorated with ``@kernel``, ``@inline_kernel`` or
``@parallel_kernel`` (``plant_sim/jit.py``), so plain mutmut would never touch the maths.

Those three decorators register nothing and, with ``NUMBA_DISABLE_JIT=1`` (set by
scripts/mutation), return the function itself. This wrapper lets mutmut treat a function whose
only decorators are those three like an undecorated one: the mutant copies keep the decorator
(a no-op without the JIT), the decorators' own arguments are still never mutated, and the
source files stay as they are. Any other decorator is still skipped, as mutmut does.

Usage: ``python scripts/mutmut_kernels.py <mutmut arguments>`` (as the ``mutmut`` command).
Before running, it checks on a two-line kernel that the patch takes effect, so a mutmut whose
internals changed fails loudly here instead of scoring the kernels as absent.
"""

from __future__ import annotations

import ast
import glob
import os
import sys
import tomllib
from pathlib import Path

import libcst as cst
from mutmut.mutation import file_mutation

#: The decorators of plant_sim/jit.py: compile only, register nothing.
KERNEL_DECORATORS = frozenset({"kernel", "inline_kernel", "parallel_kernel"})


def is_kernel(node: cst.CSTNode) -> bool:
    """A function whose decorators are all bare names of :data:`KERNEL_DECORATORS`."""
    return (isinstance(node, cst.FunctionDef) and len(node.decorators) > 0
            and all(isinstance(d.decorator, cst.Name) and d.decorator.value in KERNEL_DECORATORS
                    for d in node.decorators))


def kernel_mutant_prefixes() -> set[str]:
    """``module.x_name`` of every kernel in the files mutmut mutates (``only_mutate``): the
    prefix of its mutants' names."""
    cfg = tomllib.loads(Path("pyproject.toml").read_text())["tool"]["mutmut"]
    out: set[str] = set()
    for pattern in cfg["only_mutate"]:
        for path in sorted(glob.glob(pattern)):
            module = path.removesuffix(".py").replace("/", ".").removesuffix(".__init__")
            for node in ast.parse(Path(path).read_text()).body:
                if (isinstance(node, ast.FunctionDef) and node.decorator_list
                        and all(isinstance(d, ast.Name) and d.id in KERNEL_DECORATORS
                                for d in node.decorator_list)):
                    out.add(f"{module}.x_{node.name}")
    return out


def patch() -> None:
    """Make :class:`mutmut.mutation.file_mutation.MutationVisitor` mutate kernels."""
    visitor = file_mutation.MutationVisitor
    original = visitor._skip_node_and_children

    def skip(self: file_mutation.MutationVisitor, node: cst.CSTNode) -> bool:
        if not is_kernel(node):
            return original(self, node)
        # what mutmut checks for an undecorated function before its decorator rule
        position = self.get_metadata(file_mutation.PositionProvider, node, None)
        if position and position.start.line in self._ignored_node_lines:
            self.ignored_functions.add(node.name.value)
            return True
        return node.name.value in file_mutation.NEVER_MUTATE_FUNCTION_NAMES

    visitor._skip_node_and_children = skip


def self_check() -> None:
    """Fail unless a kernel and only a kernel of the decorated functions gets mutants."""
    code = ("@kernel\ndef f(a):\n    return a + 1\n\n"
            "@other\ndef g(a):\n    return a + 1\n")
    names = file_mutation.mutate_file_contents("check.py", code).mutant_names
    kernels = [n for n in names if n.startswith("x_f__mutmut_")]
    others = [n for n in names if n.startswith("x_g__mutmut_")]
    if not kernels or others:
        sys.exit("mutmut_kernels: the patch for decorated kernels does not work with this mutmut "
                 f"(kernel mutants {len(kernels)}, other decorated {len(others)}); see "
                 "docs/mutation.md")


def main() -> None:
    if os.environ.get("NUMBA_DISABLE_JIT") != "1":
        sys.exit("mutmut_kernels: set NUMBA_DISABLE_JIT=1 (the mutants run as plain Python; "
                 "numba cannot compile mutmut's trampolines)")
    patch()
    self_check()
    from mutmut.__main__ import cli

    cli()


if __name__ == "__main__":
    main()
