"""Documentation that is generated from code stays current."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from auv_formation.ros.topics import topics_markdown
from tests.conftest import paper_config

ROOT = Path(__file__).resolve().parents[1]


def test_topics_md_matches_the_graph() -> None:
    assert (ROOT / "docs" / "topics.md").read_text() == topics_markdown(paper_config()), (
        "docs/topics.md is stale: regenerate it with topics_markdown(config/paper.yaml)")


def test_readme_quick_start_has_exactly_two_commands() -> None:
    text = (ROOT / "README.md").read_text()
    section = text.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    block = section.split("```sh", 1)[1].split("```", 1)[0]
    commands = [ln for ln in block.splitlines() if ln.strip() and not ln.startswith("#")]
    assert [c.split()[0] for c in commands] == ["scripts/run", "scripts/test"]
    ci = (ROOT / ".ci" / "run").read_text()
    assert "scripts/test" in ci


def test_the_headline_numbers_in_the_docs_are_the_engines() -> None:
    """Issue 21: the README and docs/choices.md quoted survey figures that the engine no
    longer gave. The presets' table (between the headline markers, in both docs) is
    regenerated from the engine and must equal the docs' copy; and the numbers the prose and
    the other tables quote from it must be in the text as the engine gives them (when one of
    these sentences is reworded, reword its quote here: it is the check that it is true)."""
    from auv_formation.headline import DOCS, current_block, headline, headline_table, sci

    rows = headline()
    table = headline_table(rows)
    for rel in DOCS:
        assert current_block((ROOT / rel).read_text()) == table, (
            f"{rel}: the headline table is stale: python -m auv_formation.headline --write")
    h = {r.preset: r for r in rows}
    # the README's quotes are in the README or in the result pages moved out of it
    readme = "\n".join((ROOT / rel).read_text() for rel in (
        "README.md", "docs/results.md", "docs/thrusters.md"))
    choices = (ROOT / "docs" / "choices.md").read_text()

    def pair(r, values, fmt) -> str:
        return " / ".join(fmt(v) for v in values)

    def worst(r) -> str:
        w = r.worst
        return f"{r.messages[w]} ({r.saving_pct[w]:.1f} %), {sci(r.worst_tail)}"

    p, e, t = h["paper"], h["efficient"], h["thrusters"]
    quotes = {
        "README.md": [
            *(f"| follower {i + 1}, ours | " + " | ".join(
                f"{u} ({s:.1f} %)" for u, s in zip(p.updates[i], p.updates_saving_pct[i],
                                                    strict=True))
              + f" | {p.messages[i]} ({p.saving_pct[i]:.1f} %) |" for i in range(2)),
            f"| paper's scheme (`config/paper.yaml`) | {pair(p, p.messages, str)} | "
            f"{pair(p, p.saving_pct, lambda v: f'{v:.1f}')} % | "
            f"{pair(p, p.tail_rms_e1, sci)} |",
            f"| **`config/efficient.yaml`** | **{pair(e, e.messages, str)}** | "
            f"**{pair(e, e.saving_pct, lambda v: f'{v:.1f}')} %** | "
            f"**{pair(e, e.tail_rms_e1, sci)}** |",
            f"`count` shows {pair(e, e.messages, str)} wrench messages "
            f"({pair(e, e.saving_pct, lambda v: f'{v:.1f}')} %)",
            *(f"{r.messages[r.worst]} {'messages ' if r.preset == 'survey' else ''}"
              f"({r.saving_pct[r.worst]:.1f} %) at {sci(r.worst_tail)}"
              for r in (h["survey"], h["fast_circle"])),
            f"| **governor + integral trigger (`config/thrusters.yaml`)** | "
            f"**{pair(t, t.messages, str)}** | "
            f"**{pair(t, t.saving_pct, lambda v: f'{v:.1f}')} %** | "
            f"**{pair(t, t.tail_rms_e1, sci)}** |",
        ],
        "docs/choices.md": [
            f"| paper's scheme (switching, sgn) | {worst(p)} |",
            "| **`config/efficient.yaml` (integral, zoh observer, alpha held 0.25 s)** | "
            f"**{worst(e)}** | **{worst(h['survey'])}** | "
            f"**{worst(h['fast_circle'])}** |",
        ],
    }
    for rel, text in (("README.md", readme), ("docs/choices.md", choices)):
        for q in quotes[rel]:
            assert " ".join(q.split()) in " ".join(text.split()), f"{rel} does not say: {q}"
    assert all(r.completed and r.violations == 0 for r in rows)


def test_config_md_lists_every_key_with_its_unit_and_the_loaders_own_rules() -> None:
    """Issue 20: 66 of 87 config keys appeared nowhere in docs/ or the README. docs/config.md
    is generated from the dataclasses (keys, types, defaults), the fields' own unit comments
    and the validator's answers to probe values, and must equal the file; every key has a unit
    (or says it is not a quantity) and at least one probe per number key is refused."""
    from auv_formation.config.docs import UNITS, config_keys, config_markdown

    sections = config_keys()
    keys = [r for _, rows in sections.values() for r in rows]
    undocumented = [r.key for r in keys if not r.unit and UNITS.get(r.key) != ""]
    assert undocumented == [], f"keys with no unit comment and no UNITS entry: {undocumented}"
    stale = sorted(set(UNITS) - {r.key for r in keys})
    assert stale == [], f"UNITS names keys that do not exist: {stale}"
    numbers = [r for r in keys if r.type.startswith("number")]
    assert numbers and all(any(msg != "accepted" for _, msg in r.refused) for r in numbers
                           if r.refused and (r.key.split(".")[0] != "model"
                                             or r.key[6:] in {"m", "I_y", "I_z"}))
    named = re.compile(r"(--steps|[a-z_]+(\[\d+\])?(\.[A-Za-z_][A-Za-z0-9_]*(\[\d+\])*)*) = ")
    for r in keys:  # a refusal names a key (its own, or the one a rule ties it to)
        for _, msg in r.refused:
            assert msg == "accepted" or named.match(msg), (r.key, msg)
    own = [r for r in keys if r.refused and any(
        msg.startswith(r.key.replace("[]", "[0]")) for _, msg in r.refused)]
    assert len(own) >= 0.8 * len([r for r in keys if r.refused]), (
        "most keys' probes must be refused under their own name")
    assert (ROOT / "docs" / "config.md").read_text() == config_markdown(), (
        "docs/config.md is stale: regenerate it with "
        "python -m auv_formation.config.docs > docs/config.md")


def test_architecture_md_names_every_floor_of_the_layering_test() -> None:
    """docs/architecture.md's floor table is the layering test's FLOORS, in words: a module
    given a floor there must be named on the page, on the row of that floor."""
    from tests.test_layering import FACADES, FLOOR_NAMES, FLOORS, INDEPENDENT

    text = (ROOT / "docs" / "architecture.md").read_text()
    rows = {i: next(ln for ln in text.splitlines() if ln.startswith(f"| {i + 1}. "))
            for i in range(len(FLOOR_NAMES))}
    misplaced = [m for m, floor in FLOORS.items() if f"`{m}`" not in rows[floor]]
    assert misplaced == [], f"docs/architecture.md does not list on their floor: {misplaced}"
    assert all(f"`{p}`" in text for p in INDEPENDENT)
    assert all(f"`{m.replace('.', '/')}/__init__.py`" in text for m in FACADES)


def test_the_readme_stress_table_lists_every_regime_hold_outs_last() -> None:
    """Issue 21: the README's results table has every stress regime, the hold-outs last and
    marked, each with both designs (cheap: reads the table, runs nothing)."""
    from auv_formation.stress_table import BEGIN, END, HOLDOUTS, SCENARIOS

    readme = (ROOT / "docs" / "results.md").read_text()
    assert readme.count(BEGIN) == 1 and readme.count(END) == 1
    body = readme.split(BEGIN, 1)[1].split(END, 1)[0]
    rows = [ln for ln in body.splitlines() if ln.startswith("| `")]
    names = [ln.split("`")[1] for ln in rows]
    assert names == [*SCENARIOS, *HOLDOUTS]
    assert all(("(hold-out)" in ln) == (n in HOLDOUTS) for n, ln in zip(names, rows,
                                                                          strict=True))
    for ln in rows:  # messages (saving), per second, tail, ratio, crossings, target: x2
        cells = [c.strip() for c in ln.strip("|").split("|")]
        assert len(cells) == 16 and cells[7].startswith("x") and cells[13].startswith("x")


#: how far a number in the regenerated stress table may be from the committed copy: the
#: trigger's decisions over 6000 steps differ in the last bit between CPUs. Measured
#: 2026-12-17 on an AMD EPYC (AVX2) against the pinning machine: the efficient design's cells
#: all equal, the previous design's up to 0.6 % in messages and 3.3 % in tail error (rounded
#: to two digits, 6.3e-5 -> 6.1e-5). Words (yes / **no**, names) must be equal.
STRESS_RTOL = 0.06

_NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def _same_cell(a: str, b: str) -> bool:
    if a == b:
        return True
    if _NUMBER.sub("#", a) != _NUMBER.sub("#", b):
        return False
    pairs = zip(map(float, _NUMBER.findall(a)), map(float, _NUMBER.findall(b)), strict=True)
    return all(abs(x - y) <= STRESS_RTOL * max(abs(x), abs(y)) for x, y in pairs)


@pytest.mark.slow
def test_the_readme_stress_table_is_the_engines() -> None:
    """The stress table regenerated from the engine (about 120 runs, a minute or two
    compiled) equals the committed copy in docs/results.md, word for word and each number to
    STRESS_RTOL."""
    from auv_formation.stress_table import BEGIN, END, stress_rows, stress_table

    readme = (ROOT / "docs" / "results.md").read_text()
    block = BEGIN + readme.split(BEGIN, 1)[1].split(END, 1)[0] + END
    fresh = stress_table(stress_rows())
    old_rows, new_rows = block.splitlines(), fresh.splitlines()
    stale = "docs/results.md: the stress table is stale: python -m auv_formation.headline --write"
    assert len(old_rows) == len(new_rows), stale
    for old_row, new_row in zip(old_rows, new_rows, strict=True):
        cells = list(zip(old_row.split("|"), new_row.split("|"), strict=False))
        assert old_row.count("|") == new_row.count("|") and all(
            _same_cell(a.strip(), b.strip()) for a, b in cells), (stale, old_row, new_row)


def test_the_stress_cell_comparison_bites() -> None:
    assert _same_cell("1558 (94.8 %)", "1549 (94.8 %)") and _same_cell("6.3e-5", "6.1e-5")
    assert not _same_cell("1558 (94.8 %)", "1400 (94.8 %)")
    assert not _same_cell("yes", "**no**") and not _same_cell("x5.2", "5.2")


def test_the_readme_is_a_front_door_and_its_links_resolve() -> None:
    """Issue 20: the README was 622 lines, 230 of them measured results before "What is where".
    It is now what it is, the two commands, the headline table, the performance table (issue 23),
    what is where, ROS 2 and how to run variants, in at most 200 lines, with the rest in docs/;
    every relative link in it and in docs/ resolves."""
    import re

    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) <= 200, "README.md is a front door: move detail to docs/"
    heads = [ln for ln in readme.splitlines() if ln.startswith("## ")]
    assert heads[:4] == ["## Quick start", "## Results", "## Performance", "## What is where"]
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", page.read_text()):
            if not re.match(r"[a-z]+://", target):
                assert (page.parent / target).exists(), f"{page.name}: broken link {target}"
