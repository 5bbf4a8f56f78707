"""scripts/mutation_sample.py: the sample's allocation over files, its reproducibility, and the
interval its score is reported with, and the by-hand route's choice of tests per mutant (without
running mutmut)."""

from __future__ import annotations

import math
import sys
import tomllib
from pathlib import Path

from hypothesis import given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
from mutation_sample import (
    MODULE_TESTS,
    allocate,
    module_tests,
    mutant_function,
    mutant_module,
    stratified_sample,
    wilson,
)


@settings(max_examples=300, deadline=None)
@given(sizes=st.dictionaries(st.text("abcdef", min_size=1, max_size=3),
                             st.integers(1, 3000), min_size=1, max_size=25),
       n=st.integers(1, 5000))
def test_allocation_is_proportional_and_adds_up(sizes: dict[str, int], n: int) -> None:
    share = allocate(sizes, n)
    total = sum(sizes.values())
    assert sum(share.values()) == min(n, total)
    for k, v in sizes.items():
        assert 0 <= share[k] <= v
        assert abs(share[k] - min(n, total) * v / total) < 1.0 + 1e-9


def test_the_sample_is_reproducible_and_drawn_from_every_file() -> None:
    names = {f"f{i}.py": [f"m{i}_{j}" for j in range(100 * (i + 1))] for i in range(4)}
    a, b = stratified_sample(names, 100, 19), stratified_sample(names, 100, 19)
    assert a == b and len(a) == len(set(a)) == 100
    assert a != stratified_sample(names, 100, 20)
    per_file = {f: sum(x in v for x in a) for f, v in names.items()}
    assert per_file == {"f0.py": 10, "f1.py": 20, "f2.py": 30, "f3.py": 40}


@settings(max_examples=300, deadline=None)
@given(n=st.integers(1, 2000), frac=st.floats(0, 1))
def test_wilson_interval_contains_the_estimate_and_narrows_with_n(n: int, frac: float) -> None:
    k = round(frac * n)
    lo, hi = wilson(k, n)
    assert 0.0 <= lo <= k / n <= hi <= 1.0
    lo4, hi4 = wilson(4 * k, 4 * n)
    assert hi4 - lo4 < hi - lo
    # the textbook value: 85 of 100 gives 76.7-90.7 %
    assert [round(100 * x, 1) for x in wilson(85, 100)] == [76.7, 90.7]
    assert not math.isnan(lo)


def test_byhand_finds_each_mutants_module_function_and_tests() -> None:
    name = "plant_sim.plant.xǁPlantǁ__init____mutmut_139"
    assert (mutant_module(name), mutant_function(name)) == ("plant_sim.plant", "__init__")
    name = "auv_formation.triggers.message.x_integral_rule__mutmut_19"
    assert mutant_module(name) == "auv_formation.triggers.message"
    assert mutant_function(name) == "integral_rule"
    root = Path(__file__).resolve().parents[1]
    cfg = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["mutmut"]
    selection = cfg["pytest_add_cli_args_test_selection"]
    # the package key of the triggers, not the whole selection; governor_plan is not governor
    assert module_tests("auv_formation.triggers.message", selection)[0] == "tests/test_triggers.py"
    assert "tests/test_governor_reference_edges.py" not in module_tests(
        "auv_formation.governor_plan", selection)
    assert module_tests("auv_formation.not_listed", selection) == selection
    # every file named for a module is in the selection (and exists)
    for files in MODULE_TESTS.values():
        for t in files:
            assert f"tests/{t}.py" in selection and (root / "tests" / f"{t}.py").exists()
