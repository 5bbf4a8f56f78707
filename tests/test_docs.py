"""Documentation that is generated from code stays current."""

from __future__ import annotations

from pathlib import Path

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
