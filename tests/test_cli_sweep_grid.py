"""``sweep`` refuses a bad grid before it compiles anything: on a cold kernel cache a typo in
``--scale`` once cost minutes of compilation and a second line ("compiling ...") before the
one-line error."""

from __future__ import annotations

import pytest

from auv_formation.cli import main
from tests.conftest import PAPER


@pytest.mark.parametrize("flags", [["--scale", "bogus"], ["--grid", "0"],
                                   ["--tolerance-grid", "-1"]])
def test_a_bad_grid_is_refused_before_compiling(flags: list[str], tmp_path, monkeypatch,
                                                capsys) -> None:
    import auv_formation.compile as compile_mod

    def refuse(*_a, **_k):
        raise AssertionError("sweep compiled before checking its grid")

    monkeypatch.setattr(compile_mod, "ensure_compiled", refuse)
    rc = main(["sweep", str(PAPER), "--out", str(tmp_path / "out"), *flags])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert len(err) == 1 and flags[0] in err[0], err
