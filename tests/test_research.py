"""The research scripts (research/designs.py, research/tables.py) on runs that stop early:
no tail figure is invented (issue 21: a stopped run scored tail RMS e1 = 0)."""

from __future__ import annotations

import importlib.util
import json
import statistics
import sys
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _load(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(f"research_{name}",
                                                  ROOT / "research" / f"{name}.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def test_designs_records_a_stopped_run_without_a_tail(monkeypatch: pytest.MonkeyPatch) -> None:
    designs = _load("designs")
    monkeypatch.setitem(designs.LINKS, "surge", ["followers[1].initial_velocity=[6, 0, 0, 0, 0]"])
    records = designs.measure("paper", "surge", 200)
    assert len(records) == len(designs.DESIGNS)
    for r in records:
        assert r["steps_done"] < 100 and r["stop_reason"]
        assert r["worst_tail_rms_e1"] is None and set(r["tail_rms_e1"]) == {None}
        assert r["violations"] >= 1
    json.loads(json.dumps(designs.json_safe(records)),
               parse_constant=lambda c: pytest.fail(f"not JSON: {c}"))
    tables = _load("tables")
    for r in records:
        text = tables.cell(r)
        assert "tail n/a (stopped at step" in text and "e-" not in text


def test_tables_cell_of_a_completed_run() -> None:
    tables = _load("tables")
    r = {"messages": [1473, 1405], "saving_pct": [95.09, 95.32], "worst_tail_rms_e1": 5.3e-5,
         "violations": 0, "steps_done": 30000, "steps": 30000}
    assert tables.cell(r) == "1473 (95.1 %), 5.3e-05"


def _e(x: float) -> str:
    """3.09e-02 -> '3.1e-2', the docs' way of writing an error."""
    mant, exp = f"{x:.1e}".split("e")
    return f"{mant}e{int(exp)}"


def _row(text: str, first: str) -> list[str]:
    (line,) = [ln for ln in text.splitlines() if ln.startswith(f"| {first} |")]
    return [c.strip() for c in line.strip().strip("|").split("|")]


def test_the_realistic_studies_figures_in_the_docs_are_the_csvs() -> None:
    """docs/results.md's table of the realistic preset's Monte Carlo studies is what
    research/realistic_mc/compare.py computes from the studies' CSVs (issue 21: numbers in the
    docs come from the code's outputs, and a test fails when they drift): the preset, its fair
    baseline and its time-triggered twin, and the three previous presets (``drift2/``,
    ``hold03/``, ``hold0/``) with their twins."""
    cmp = _load("realistic_mc/compare")
    text = (ROOT / "docs" / "results.md").read_text()
    choices = (ROOT / "docs" / "choices.md").read_text()
    base = cmp.load("baseline")
    b = cmp.figures(base)
    cells = _row(text, "fair baseline")
    assert cells[1] == str(b["completed"]) and cells[2].startswith(f"{b['stopped']} (")
    assert cells[4] == _e(b["true_median"])
    for sub, first, twin, who in (
            ("", "`config/realistic.yaml`", "time-triggered with the preset's law, drift "
             "filter and 0.1 s low-pass", "the preset"),
            ("drift2", "*before*: the drift filter at tolerance 0.008, no resend", "*before*: "
             "its time-triggered twin, the same", "the previous preset"),
            ("hold03", "*before that*: the held law at tolerance 0.04, no drift filter",
             "*before that*: its time-triggered twin (0.2 s low-pass)", "that preset"),
            ("hold0", "*earlier*: the paper's law at tolerance 0.045", "*earlier*: its "
             "time-triggered twin", "the first preset")):
        preset, filt = cmp.load("preset", sub), cmp.load("time_filtered", sub)
        f = cmp.figures(preset)
        r = cmp.ratios(preset, base)
        cells = _row(text, first)
        assert cells[1] == str(f["completed"])
        if f["stopped"]:
            assert cells[2].startswith(f"{f['stopped']} (")
        else:
            assert cells[2] == "0"
        assert cells[3] == f"{f['saving_min']:.1f} / {f['saving_median']:.1f} %"
        assert cells[4] == f"{_e(f['true_median'])} / {_e(f['true_max'])}"
        assert cells[5] == f"x{statistics.median(r):.2f} / x{r[-1]:.2f}"
        t = cmp.figures(filt)
        rt = cmp.ratios(preset, filt)
        cells = _row(text, twin)
        assert cells[1] == str(t["completed"]) and cells[2] == str(t["stopped"])
        assert cells[4] == f"{_e(t['true_median'])} / {_e(t['true_max'])}"
        assert cells[5] == f"{who}: x{statistics.median(rt):.2f} / x{rt[-1]:.2f}"
        assert f"x{statistics.median(rt):.2f} / x{rt[-1]:.2f}" in choices
        assert f"{f['saving_min']:.1f} / {f['saving_median']:.1f} %" in choices


def test_the_realistic_screen_table_in_the_docs_is_the_csv() -> None:
    """docs/choices.md's 40-run screen of the realistic preset's design space is what
    research/realistic_mc/screen.py computes from screen.csv, and its preset row is the first
    40 seeds of the 200-run study."""
    screen = _load("realistic_mc/screen")
    rows = {t["variant"]: t for t in screen.table()}
    assert set(rows) == set(screen.VARIANTS)
    choices = (ROOT / "docs" / "choices.md").read_text()
    for name in rows:
        (line,) = [ln for ln in choices.splitlines() if ln.startswith(f"| `{name}` |")]
        assert line == screen.row_text(rows[name]), name
    cmp = _load("realistic_mc/compare")
    preset = cmp.load("preset")
    mine = {int(r["seed"]): r for r in screen._read() if r["variant"] == screen.PRESET}
    assert sorted(mine) == list(range(40))
    for seed, r in mine.items():
        assert r["wrench_max"] == str(max(int(preset[seed]["wrench_auv1"]),
                                          int(preset[seed]["wrench_auv2"])))
        assert r["true_tail"] == preset[seed]["tail_rms_true_e1_max"]


def test_the_performance_table_in_the_readme_is_the_bench_runs() -> None:
    """README's performance table is what research/bench/table.py makes of the two recorded
    ``auv-formation bench --json`` runs (research/bench/*.json), so it cannot drift from them."""
    table = _load("bench/table")
    readme = (ROOT / "README.md").read_text()
    start = readme.index("<!-- performance: generated")
    block = readme[readme.index("\n", start) + 1:readme.index("<!-- performance: end -->")]
    assert block.strip() == table.table()
    for name in ("before.json", "before_extra.json", "after.json"):
        assert json.loads((ROOT / "research" / "bench" / name).read_text())
