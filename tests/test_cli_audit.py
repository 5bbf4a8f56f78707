"""Every command of ``auv-formation`` and every console script, with bad values for its flags
(negative, zero, huge, NaN, inf, the wrong type, a missing file, a directory for a file, an
unwritable or impossible output place): each is one line naming the flag (or the path), the
value and the rule, exit status 2, before any work, never a traceback.

The parametrisation is checked against the parsers themselves: every flag of every command
has at least one case here (``test_every_flag_of_every_command_has_a_case``), so a new flag
without a bad-value case fails."""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import pytest

from auv_formation.cli import build_parser, main
from tests.conftest import PAPER

BIN = Path(sys.executable).parent
#: a place no process can create anything in, root included (sysfs)
UNWRITABLE = "/sys/auv-formation-audit"

NUM = ["-1", "0", "1e400", "nan", "inf", "abc"]  # for flags that must be > 0 (or >= 1)

# (argv with placeholders, flag or path the line names, words of the rule); placeholders:
# CFG the paper config, OUT a new directory, FILE an existing file, DIR an existing
# directory, MISSING a path that does not exist, RO a path under UNWRITABLE
CASES: list[tuple[list[str], str, str]] = []


def _case(argv: list[str], flag: str, rule: str) -> None:
    CASES.append((argv, flag, rule))


# -- the config flags every scenario command shares
for cmd, extra in (("simulate", []), ("launch", ["--bag", "OUT"]),
                   ("montecarlo", ["--out", "OUT"]), ("sweep", ["--out", "OUT"])):
    base = [cmd, "CFG", *extra]
    _case([cmd, "MISSING", *extra], "MISSING", "cannot read the file")
    _case([cmd, "DIR", *extra], "DIR", "is a directory, not a regular file")
    _case([*base, "--set", "nokey"], "--set nokey", "key=value")
    _case([*base, "--set", "simulation.dt=-1"], "simulation.dt", "must be > 0")
    _case([*base, "--set", "simulation.dt=.nan"], "simulation.dt", "finite")
    _case([*base, "--set", "controller.c2=abc"], "controller.c2", "must be a number")
    for v, rule in (("-1", ">= 1"), ("0", ">= 1"), ("nan", "integer"), ("inf", "integer"),
                    ("abc", "integer"), ("2.5", "integer"), ("1e400", "at most 100 digits"),
                    (str(10**15), "must be <= 2147483647 s"), ("2e11", "of memory")):
        _case([*base, "--steps", v], "--steps", rule)
    if cmd != "sweep":
        _case([*base, "--trigger", "bogus"], "--trigger", "must be one of switching")
        _case([*base, "--observer", "bogus"], "--observer", "must be one of rsdaso")

# -- the draw flags (simulate --seed and montecarlo)
for cmd, extra in (("simulate", ["--seed", "1"]), ("montecarlo", ["--out", "OUT"])):
    base = [cmd, "CFG", *extra]
    for v, rule in (("-0.1", "[0, 1)"), ("1", "[0, 1)"), ("1e300", "[0, 1)"),
                    ("nan", "finite"), ("inf", "finite"), ("abc", "must be a number")):
        _case([*base, "--model-error", v], "--model-error", rule)
        _case([*base, "--margin", v], "--margin", rule)
    _case([*base, "--model-draw", "bogus"], "--model-draw", "must be one of uniform")
    for flag, good in (("--disturbance-scale", "1"), ("--velocity", "0"), ("--noise", "0")):
        for v, rule in ((f"-1,{good}", "must be"), (f"1e300,{good}", "must be"),
                        (f"nan,{good}", "finite"), (f"inf,{good}", "finite"),
                        ("abc", "two numbers"), ("1", "two numbers")):
            _case([*base, flag, v], flag, rule)
_case(["simulate", "CFG", "--seed", "-1"], "--seed", "[0, 9223372036854775807]")
_case(["simulate", "CFG", "--seed", "1e30"], "--seed", "[0, 9223372036854775807]")
_case(["simulate", "CFG", "--seed", "abc"], "--seed", "integer")
_case(["simulate", "CFG", "--noise", "0.01,0.5"], "--noise", "add --seed")

# -- simulate
_case(["simulate", "CFG", "--summary-json", "DIR"], "--summary-json", "is a directory")
_case(["simulate", "CFG", "--summary-json", "RO/s.json"], "--summary-json", "not writable")
_case(["simulate", "CFG", "--summary-json", "FILE/s.json"], "--summary-json", "is a file")
_case(["simulate", "CFG", "--no-progress=1"], "--no-progress", "takes no value")

# -- launch
_case(["launch", "CFG", "--bag", "DIR"], "--bag", "already exists")
_case(["launch", "CFG", "--bag", "RO/b"], "--bag", "not writable")
_case(["launch", "CFG", "--bag", "FILE/b"], "--bag", "is a file")
_case(["launch", "CFG", "--bag", "OUT", "--count-json", "DIR"], "--count-json", "is a directory")
_case(["launch", "CFG", "--bag", "OUT", "--count-json", "RO/c.json"], "--count-json",
      "not writable")
_case(["launch", "CFG", "--bag", "OUT", "--only", ","], "--only", "empty item")
_case(["launch", "CFG", "--bag", "OUT", "--only", "bogus"], "--only", "must be plant, leader")
_case(["launch", "CFG", "--bag", "OUT", "--executor", "bogus"], "--executor",
      "must be one of single, events")
_case(["launch", "CFG", "--bag", "OUT", "--clock", "bogus"], "--clock", "must be one of sim")
_case(["launch", "CFG", "--bag", "OUT", "--composed=1"], "--composed", "takes no value")
_case(["launch", "CFG", "--bag", "OUT", "--no-count=1"], "--no-count", "takes no value")

# -- bench
for v, rule in (("-1", "[1, 100]"), ("0", "[1, 100]"), ("1000", "[1, 100]"),
                ("nan", "integer"), ("inf", "integer"), ("abc", "integer")):
    _case(["bench", "--repeats", v], "--repeats", rule)
_case(["bench", "--json", "DIR"], "--json", "is a directory")
_case(["bench", "--json", "RO/b.json"], "--json", "not writable")
_case(["bench", "--quick=1"], "--quick", "takes no value")
_case(["bench", "--no-ros=1"], "--no-ros", "takes no value")

# -- recover, count, report
_case(["recover", "MISSING"], "MISSING", "")
_case(["recover", "FILE"], "FILE", "")
_case(["recover", "DIR", "--out", "RO/r"], "", "")
_case(["recover", "DIR", "--no-progress=1"], "--no-progress", "takes no value")
_case(["count", "MISSING"], "MISSING", "")
_case(["count", "FILE"], "FILE", "")
_case(["count", "DIR", "--baseline", "MISSING"], "", "")
_case(["count", "DIR", "--json", "DIR"], "--json", "is the bag directory")
_case(["count", "DIR", "--json", "RO/c.json"], "--json", "not writable")
_case(["report", "MISSING"], "MISSING", "")
_case(["report", "DIR", "--out", "FILE"], "--out", "not a directory")
_case(["report", "DIR", "--out", "RO/r"], "--out", "not writable")
_case(["report", "DIR", "--observer-runs", "MISSING", "MISSING"], "--observer-runs",
      "needs a value")
for v, rule in (("-1", "[1, 256]"), ("0", "[1, 256]"), ("1000", "[1, 256]"),
                ("nan", "integer"), ("inf", "integer"), ("abc", "integer")):
    _case(["report", "DIR", "--jobs", v], "--jobs", rule)
    _case(["sweep", "CFG", "--out", "OUT", "--jobs", v], "--jobs", rule)
    _case(["montecarlo", "CFG", "--out", "OUT", "--jobs", v], "--jobs", rule)
_case(["report", "DIR", "--baseline", "MISSING"], "", "")
_case(["report", "DIR", "--all=1"], "--all", "takes no value")
_case(["report", "DIR", "--gif=1"], "--gif", "takes no value")

# -- discovery-server
for v, rule in (("-1", "[1, 65535]"), ("0", "[1, 65535]"), ("70000", "[1, 65535]"),
                ("nan", "integer"), ("inf", "integer"), ("abc", "integer")):
    _case(["discovery-server", "--port", v], "--port", rule)
for v, rule in (("-1", "[0, 255]"), ("300", "[0, 255]"), ("nan", "integer"),
                ("abc", "integer")):
    _case(["discovery-server", "--id", v], "--id", rule)
for v in ("x", "999.1.1.1", "", "nan"):
    _case(["discovery-server", "--address", v], "--address", "IPv4")

# -- sweep
_case(["sweep", "CFG"], "--out", "required")
_case(["sweep", "CFG", "--out", "FILE"], "--out", "not a directory")
_case(["sweep", "CFG", "--out", "RO/s"], "--out", "not writable")

# -- params (the ROS params file)
_case(["params", "MISSING", "--out", "FILE"], "MISSING", "cannot read the file")
_case(["params", "CFG", "--out", "FILE", "--set", "nokey"], "--set nokey", "key=value")
_case(["params", "CFG", "--out", "FILE", "--set", "trigger.s1=-1"], "trigger.s1", "must be > 0")
_case(["params", "CFG", "--out", "FILE", "--bag", "DIR"], "--bag", "already exists")
_case(["params", "CFG", "--out", "CFG"], "--out", "is the input CONFIG")
_case(["params", "CFG", "--out", "DIR"], "--out", "is a directory")
_case(["params", "CFG", "--out", "RO/p.yaml"], "--out", "not writable")
for flag in ("--grid", "--tolerance-grid"):
    for v, rule in (("-1", "> 0"), ("0", "> 0"), ("1e400", "> 0"), ("nan", "> 0"),
                    ("inf", "> 0"), ("abc", "numbers"), (",", "empty item")):
        _case(["sweep", "CFG", "--out", "OUT", flag, v], flag, rule)
_case(["sweep", "CFG", "--out", "OUT", "--scale", "bogus"], "--scale", "must be one of")
_case(["sweep", "CFG", "--out", "OUT", "--scale", ","], "--scale", "empty item")
_case(["sweep", "CFG", "--out", "OUT", "--modes", "bogus"], "--modes", "must be one of")
_case(["sweep", "CFG", "--out", "OUT", "--modes", ","], "--modes", "empty item")
_case(["sweep", "CFG", "--out", "OUT", "--message-design", "foo"], "--message-design",
      "key=value")
_case(["sweep", "CFG", "--out", "OUT", "--message-design", "trigger.mode=time"],
      "--message-design", "which the sweep sets in every run")
_case(["sweep", "CFG", "--out", "OUT", "--set", "trigger.mode=time"], "--set",
      "which the sweep sets in every run")
_case(["sweep", "CFG", "--out", "OUT", "--no-progress=1"], "--no-progress", "takes no value")

# -- montecarlo
M = ["montecarlo", "CFG", "--out", "OUT"]
for v, rule in (("-1", "[1, 10000000]"), ("0", "[1, 10000000]"), ("1e30", "[1, 10000000]"),
                ("nan", "integer"), ("inf", "integer"), ("abc", "integer")):
    _case([*M, "--runs", v], "--runs", rule)
for v, rule in (("-1", "[1, 100000]"), ("0", "[1, 100000]"), ("1e30", "[1, 100000]"),
                ("nan", "integer"), ("abc", "integer")):
    _case([*M, "--chunk", v], "--chunk", rule)
for v, rule in (("-1", "[0, 9223372036854775807]"), ("1e30", "[0, 9223372036854775807]"),
                ("nan", "integer"), ("abc", "integer")):
    _case([*M, "--seed", v], "--seed", rule)
_case([*M, "--seed", str(2**63 - 5), "--runs", "10"], "--seed", "+ --runs - 1")
for v, rule in (("-1", "> 0"), ("0", "> 0"), ("nan", "finite"), ("inf", "finite"),
                ("abc", "number")):
    _case([*M, "--chunk-timeout", v], "--chunk-timeout", rule)
for v, rule in (("-1", "(0, 100]"), ("0", "(0, 100]"), ("1e300", "(0, 100]"),
                ("nan", "finite"), ("inf", "finite"), ("abc", "number")):
    _case([*M, "--noise-aware", v], "--noise-aware", rule)
_case(["montecarlo", "CFG", "--out", "FILE"], "--out", "not a directory")
_case(["montecarlo", "CFG", "--out", "RO/m"], "--out", "not writable")
_case([*M, "--scheduler", "notanaddress"], "--scheduler", "missing port number")
_case([*M, "--resume=1"], "--resume", "takes no value")
_case([*M, "--no-phases=1"], "--no-phases", "takes no value")
_case([*M, "--no-progress=1"], "--no-progress", "takes no value")
_case(["simulate", "CFG", "--no-phases"], "--no-phases", "add --seed")

# -- the command itself
_case([], "command", "required")
_case(["bogus"], "command", "must be one of simulate")
_case(["simulate"], "config", "required")
_case(["simulate", "CFG", "--bogus"], "--bogus", "unknown argument")


def _fill(argv: list[str], tmp: Path) -> list[str]:
    (tmp / "file").write_text("x")
    (tmp / "dir").mkdir(exist_ok=True)
    subs = {"CFG": str(PAPER), "OUT": str(tmp / "out"), "FILE": str(tmp / "file"),
            "DIR": str(tmp / "dir"), "MISSING": str(tmp / "missing.yaml")}
    out = []
    for a in argv:
        if a.startswith("RO/"):
            a = f"{UNWRITABLE}/{a[3:]}"
        elif a.startswith("FILE/"):
            a = f"{subs['FILE']}/{a[5:]}"
        out.append(subs.get(a, a))
    return out


def _id(case: tuple[list[str], str, str]) -> str:
    return " ".join(case[0])[:90]


@pytest.mark.parametrize("case", CASES, ids=[_id(c) for c in CASES])
def test_a_bad_value_is_one_line_naming_the_flag_and_exit_2(
        case: tuple[list[str], str, str], tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    argv, flag, rule = case
    filled = _fill(argv, tmp_path)
    flag = _fill([flag], tmp_path)[0] if flag else ""
    rc = main(filled)
    cap = capsys.readouterr()
    lines = [x for x in cap.err.strip().splitlines() if x.strip()]
    assert rc == 2, (filled, cap.err)
    assert len(lines) == 1 and "Traceback" not in cap.err, cap.err
    assert cap.out == "", cap.out  # nothing ran
    line = lines[0]
    if line.startswith("config error: "):
        assert line.startswith((f"config error: {flag} = ", f"config error: {flag}: ")) \
            if flag else True, line
    else:  # a bag command's own one-line problem report (count: ..., recover: ...)
        assert line.startswith(f"{filled[0]}: "), line
        assert not flag or flag in line, line
    assert rule in line, line
    assert not (tmp_path / "out").exists()


NODE_CASES = [
    (["auv-plant", "--config", "MISSING"], "MISSING", "cannot read the file"),
    (["auv-plant", "--config", "DIR"], "DIR", "is a directory"),
    (["auv-plant"], "config", "required"),  # the parameter: --config, -p or a params file
    (["auv-plant", "--config", "CFG", "--executor", "bogus"], "--executor", "must be one of"),
    (["auv-leader", "--config", "CFG", "--clock", "bogus"], "--clock", "must be one of"),
    (["auv-observer", "--config", "CFG", "--follower", "bogus"], "--follower",
     "must be one of"),
    (["auv-controller", "--config", "CFG", "--bogus"], "--bogus", "unknown argument"),
    (["auv-recorder", "--config", "CFG", "--bag", "DIR"], "--bag", "already exists"),
    (["auv-recorder", "--config", "CFG", "--bag", "RO/b"], "--bag", "not writable"),
    (["auv-recorder", "--config", "CFG"], "bag", "required"),
]


@pytest.mark.parametrize("case", NODE_CASES, ids=[_id(c) for c in NODE_CASES])
def test_a_node_entry_point_with_a_bad_value_is_one_line_and_exit_2(
        case: tuple[list[str], str, str], tmp_path: Path) -> None:
    argv, flag, rule = case
    filled = _fill(argv, tmp_path)
    proc = subprocess.run([str(BIN / filled[0]), *filled[1:]], capture_output=True,
                          text=True, timeout=120)
    lines = [x for x in proc.stderr.strip().splitlines() if x.strip()]
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    flag = _fill([flag], tmp_path)[0]
    assert lines[0].startswith((f"config error: {flag} = ", f"config error: {flag}: ")), lines
    assert rule in lines[0], lines[0]


def _flags(parser: argparse.ArgumentParser) -> dict[str, set[str]]:
    out: dict[str, set[str]] = {}
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                out[name] = {o for a in sub._actions for o in a.option_strings
                             if o.startswith("--") and o != "--help"}
    return out


def test_every_flag_of_every_command_has_a_case() -> None:
    have: dict[str, set[str]] = {}
    for argv, _flag, _rule in CASES:
        if argv:
            have.setdefault(argv[0], set()).update(a.split("=")[0] for a in argv[1:]
                                                   if a.startswith("--"))
    missing = {cmd: sorted(flags - have.get(cmd, set()))
               for cmd, flags in _flags(build_parser()).items()}
    assert not {c: m for c, m in missing.items() if m}, missing
