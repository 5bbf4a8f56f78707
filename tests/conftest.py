"""Shared fixtures: the paper configuration and cached engine runs (they are costly)."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import pytest

from auv_formation.config import ScenarioConfig, load_config

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "config" / "paper.yaml"


@cache
def paper_config(*overrides: str) -> ScenarioConfig:
    """config/paper.yaml with overrides (cached per distinct override tuple)."""
    return load_config(PAPER, list(overrides))


@cache
def paper_run(*overrides: str):
    """An engine run of the paper scenario with overrides (cached)."""
    from auv_formation.engine import simulate

    return simulate(paper_config(*overrides), progress=False)


@pytest.fixture(scope="session")
def paper_path() -> Path:
    return PAPER
