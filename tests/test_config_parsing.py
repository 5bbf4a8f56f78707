"""The YAML loader's work is bounded: a document is refused once it expands (aliases written
out) past ``MAX_NODES`` nodes, counted while composing. The work is measured as the number of
nodes the composer, the duplicate-key check and the constructor handle (never wall time)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

import auv_formation.config.parsing as loader_mod
from auv_formation.config.parsing import MAX_NODES, ConfigError, parse_yaml

EXE = Path(sys.executable).parent / "auv-formation"
#: a run of the loader that handles this many nodes is not bounded by the file (the unbounded
#: loader handles 9**9 for the file below: the counter stops it long before)
RUNAWAY = 1_000_000


def laughs(width: int, depth: int) -> str:
    """``depth`` levels, each a list of ``width`` aliases of the level before (level 0: scalars).
    """
    lines = [f"l0: &l0 [{', '.join(['x'] * width)}]"]
    for k in range(1, depth):
        lines.append(f"l{k}: &l{k} [{', '.join([f'*l{k - 1}'] * width)}]")
    return "\n".join(lines) + "\n"


def expanded_nodes(width: int, depth: int) -> int:
    """Nodes of :func:`laughs` with every alias written out: the top mapping, each level's key
    and its list (1 + width items, each item the level before)."""
    total, size = 1, 1 + width
    for _ in range(depth):
        total += 1 + size
        size = 1 + width * size
    return total


class _Work:
    """Counts the nodes handled by PyYAML's composer and constructor and by the duplicate-key
    check; raises past :data:`RUNAWAY` so that an unbounded loader fails here, fast."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.calls = 0
        compose = yaml.composer.Composer.compose_node
        construct = yaml.constructor.BaseConstructor.construct_object
        check = loader_mod._check_duplicates

        def count() -> None:
            self.calls += 1
            if self.calls > RUNAWAY:
                raise AssertionError(f"the loader handled more than {RUNAWAY} nodes")

        def compose_node(this, parent, index):  # type: ignore[no-untyped-def]
            count()
            return compose(this, parent, index)

        def construct_object(this, node, deep=False):  # type: ignore[no-untyped-def]
            count()
            return construct(this, node, deep)

        def check_duplicates(node, path, source):  # type: ignore[no-untyped-def]
            count()
            return check(node, path, source)

        monkeypatch.setattr(yaml.composer.Composer, "compose_node", compose_node)
        monkeypatch.setattr(yaml.constructor.BaseConstructor, "construct_object",
                            construct_object)
        monkeypatch.setattr(loader_mod, "_check_duplicates", check_duplicates)


def test_a_billion_laughs_file_is_refused_after_a_bounded_amount_of_work(
        monkeypatch: pytest.MonkeyPatch) -> None:
    text = laughs(9, 9)
    assert len(text.splitlines()) == 9
    assert expanded_nodes(9, 9) > 10**8
    work = _Work(monkeypatch)
    with pytest.raises(ConfigError) as exc:
        parse_yaml(text, "laughs.yaml")
    assert str(exc.value).startswith(f"laughs.yaml: expands to more than {MAX_NODES} YAML "
                                     "nodes"), exc.value
    # the file itself has 9 * 11 + 1 nodes: composing stops inside it
    assert 0 < work.calls <= 9 * 11 + 1, work.calls


def test_a_billion_laughs_config_is_one_line_and_exit_2(tmp_path: Path) -> None:
    p = tmp_path / "laughs.yaml"
    p.write_text(laughs(9, 9))
    proc = subprocess.run([str(EXE), "simulate", str(p)], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr
    assert lines[0].startswith(f"config error: {p}: expands to more than {MAX_NODES} YAML "
                               "nodes (at line "), lines[0]


@settings(max_examples=150, deadline=None)
@given(width=st.integers(1, 6), depth=st.integers(1, 7), limit=st.integers(1, 3000))
def test_the_limit_is_on_the_nodes_with_aliases_written_out(width: int, depth: int,
                                                            limit: int) -> None:
    """Accepted exactly when the expanded count (computed by hand) is within the limit; an
    accepted document is the structure with every alias written out."""
    text = laughs(width, depth)
    need = expanded_nodes(width, depth)
    if need > limit:
        with pytest.raises(ConfigError, match=f"expands to more than {limit} YAML nodes"):
            parse_yaml(text, "f.yaml", max_nodes=limit)
        return
    data = parse_yaml(text, "f.yaml", max_nodes=limit)
    level: object = ["x"] * width
    for k in range(depth):
        assert data[f"l{k}"] == level
        level = [level] * width


@pytest.mark.parametrize("text", ["a: &a [1, *a]\n", "a: &a {b: *a}\n",
                                  "a: &a [1, [2, {c: *a}]]\n"])
def test_an_alias_inside_its_own_anchor_is_refused(text: str) -> None:
    with pytest.raises(ConfigError, match=r"^f\.yaml: the alias \*a at line 1 is inside its own"
                                          r" anchor &a: the structure would be endless$"):
        parse_yaml(text, "f.yaml")


def test_the_shipped_scenarios_are_far_below_the_limit() -> None:
    root = Path(__file__).resolve().parents[1] / "config"
    for p in sorted(root.glob("*.yaml")):
        parse_yaml(p.read_text(), str(p), max_nodes=1000)  # a few hundred nodes each


def test_merge_keys_and_plain_aliases_still_load() -> None:
    data = parse_yaml("base: &b {kappa1: 2.0, kappa2: 1.0}\n"
                      "f1: {<<: *b, name: a}\nf2: *b\n", "f.yaml")
    assert data["f1"] == {"kappa1": 2.0, "kappa2": 1.0, "name": "a"}
    assert data["f2"] == {"kappa1": 2.0, "kappa2": 1.0}
