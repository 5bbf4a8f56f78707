"""Bad input, tried as a new user would, by class: every case is one line naming the key, the
value and the rule with exit status 2 (a run that cannot go on: exit 1 with its reason),
never a traceback, never a hang. Ranges are property tests (any float, any bytes, any
override path)."""

from __future__ import annotations

import dataclasses
import math
import os
import subprocess
import sys
import tempfile
import typing
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from auv_formation.cli import main
from auv_formation.config import ScenarioConfig, apply_overrides, load_config, parse_config
from auv_formation.config.parsing import ConfigError, parse_yaml

PAPER = Path(__file__).resolve().parents[1] / "config" / "paper.yaml"
EXE = Path(sys.executable).parent / "auv-formation"
RAW = yaml.safe_load(PAPER.read_text())


def _one_line(err: str) -> str:
    lines = [x for x in err.strip().splitlines() if x.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


def _cli(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    rc = main(args)
    out = capsys.readouterr()
    return rc, out.out, out.err


def _float_keys() -> list[str]:
    """Every dotted key of the schema that holds a number (per-channel lists: element 0)."""
    keys: list[str] = []

    def walk(cls: type, prefix: str) -> None:
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            tp, key = hints[f.name], f"{prefix}{f.name}"
            if dataclasses.is_dataclass(tp):
                walk(tp, key + ".")
            elif typing.get_origin(tp) is tuple and typing.get_args(tp)[0] is float:
                keys.append(key + "[0]")
            elif tp is float or float in typing.get_args(tp):
                keys.append(key)

    walk(ScenarioConfig, "")
    fcls = typing.get_type_hints(ScenarioConfig)["followers"]
    follower = typing.get_args(fcls)[0]
    for f in dataclasses.fields(follower):
        tp = typing.get_type_hints(follower)[f.name]
        if tp is not str:
            keys.append(f"followers[0].{f.name}")
    return keys


FLOAT_KEYS = _float_keys()


def _load(overrides: list[str]) -> ScenarioConfig | None:
    """The config with overrides, or None if it was refused with a ConfigError (any other
    exception fails the test)."""
    data = yaml.safe_load(PAPER.read_text())
    try:
        return parse_config(apply_overrides(data, overrides))
    except ConfigError as exc:
        assert "\n" not in str(exc)
        return None


# ----------------------------------------------------------------------------- numbers


def test_the_schema_has_the_number_keys() -> None:
    assert {"simulation.dt", "simulation.duration", "controller.c2", "disturbance.scale",
            "ros.discovery_timeout", "metrics.tail_fraction", "trigger.ell",
            "observer.mu[0]", "followers[0].kappa1"} <= set(FLOAT_KEYS)


@settings(max_examples=300, deadline=None)
@given(key=st.sampled_from(FLOAT_KEYS),
       value=st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                       st.floats(min_value=1e300, max_value=1.7e308),
                       st.integers(min_value=10**300, max_value=10**400)))
def test_any_number_in_any_key_is_accepted_or_one_config_error(key: str, value: float) -> None:
    text = repr(value) if not isinstance(value, float) or math.isfinite(value) else \
        {"nan": ".nan", "inf": ".inf", "-inf": "-.inf"}[repr(value)]
    cfg = _load([f"{key}={text}"])
    if cfg is not None:  # an accepted value leaves a config whose derived sizes are finite
        assert 1 <= cfg.simulation.steps <= 2**62 and cfg.simulation.dt_ns >= 1


@pytest.mark.parametrize(("override", "key", "rule"), [
    ("simulation.dt=1e308", "--steps", "must be <= 2147483647 s"),  # 3 steps of 1e308 s
    ("simulation.duration=1e308", "simulation.duration", "32 bits"),
    ("simulation.dt=1e-300", "simulation.dt", "whole nanoseconds"),
    ("simulation.duration=1e400", "simulation.duration", "finite"),
    ("followers[0].kappa1=.nan", "followers[0].kappa1", "must be finite"),
    ("followers[0].kappa2=[1, 1, .inf, 1, 1]", "followers[0].kappa2[2]", "must be finite"),
    ("trigger.s1=.nan", "trigger.s1", "must be finite"),
    ("ros.discovery_timeout=1e308", "ros.discovery_timeout", "<= 3600"),
    ("ros.discovery_timeout=1e-3", "ros.discovery_timeout", ">= 1"),
    ("ros.step_timeout=1e-300", "ros.step_timeout", ">= 0.1"),
    ("ros.input_watchdog=-1", "ros.input_watchdog", "0 (off) or >= 0.5 s"),
    ("ros.input_watchdog=0.01", "ros.input_watchdog", "0 (off) or >= 0.5 s"),
    ("ros.input_watchdog=0.1", "ros.input_watchdog", "a live controller acknowledges"),
    ("simulation.plant_substeps=1000000000000", "simulation.plant_substeps", "<= 1000"),
    ("metrics.tail_fraction=1e-300", "metrics.tail_fraction", "at least one step"),
    ("transport.seed=-1", "transport.seed", "non-negative integer"),
    ("transport.delay_steps=30000", "transport.delay_steps", "delivers nothing"),
    # Hurwitz by Routh, but beyond the gains' range
    ("observer.mu=[1e308, 1e308, 1e308]", "observer.mu[0]", "<= 1e+06"),
    ("trigger.ell[0].x=3", "trigger.ell[0].x", "not a section"),
    ("followers[0].offset[7]=1", "followers[0].offset[7]", "does not exist"),
    ("followers[9].name=x", "followers[9].name", "does not exist"),
    ("simulation.dt.x=1", "simulation.dt.x", "not a section"),
    ("followers.name=x", "followers.name", "not a section"),
    ("a..b=1", "a..b", "override keys look like"),
])
def test_values_that_cannot_work_are_one_line(override: str, key: str | None, rule: str | None,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    # --steps sets the duration (after --set): a duration case runs without it
    steps = [] if override.startswith("simulation.duration") else ["--steps", "3"]
    rc, out, err = _cli(["simulate", str(PAPER), "--set", override, *steps,
                         "--no-progress"], capsys)
    if key is None:
        assert rc in (0, 1) and "config error" not in err
        return
    line = _one_line(err)
    assert rc == 2 and out == ""
    assert line.startswith(f"config error: {key} = "), line
    assert rule in line, line


@settings(max_examples=200, deadline=None)
@given(mantissa=st.integers(min_value=-999, max_value=999),
       dot=st.sampled_from(["", ".", ".5"]), mark=st.sampled_from("eE"),
       sign=st.sampled_from(["", "+", "-"]), exponent=st.integers(min_value=0, max_value=30))
def test_exponent_literals_are_numbers(mantissa: int, dot: str, mark: str, sign: str,
                                       exponent: int) -> None:
    text = f"{mantissa}{dot}{mark}{sign}{exponent}"
    assert parse_yaml(f"x: {text}") == {"x": float(text)}


def test_exponent_literals_in_a_file_and_in_set(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    text = PAPER.read_text().replace("dt: 0.01", "dt: 1e-2")
    assert "dt: 1e-2" in text
    p = tmp_path / "c.yaml"
    p.write_text(text)
    cfg = load_config(p, ["controller.c2=2e0", "trigger.s1=1E-2"])
    assert cfg.simulation.dt == 0.01 and cfg.controller.c2 == 2.0 and cfg.trigger.s1 == 0.01
    rc, _, err = _cli(["simulate", str(p), "--set", "controller.c2=1e4", "--steps", "2",
                       "--no-progress"], capsys)
    assert "must be a number" not in err and rc in (0, 1)


# ----------------------------------------------------------------------------- files


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(junk=st.binary(min_size=1, max_size=200))
def test_any_non_utf8_file_is_one_line(junk: bytes, capsys: pytest.CaptureFixture[str]) -> None:
    try:
        junk.decode("utf-8")
        is_text = True
    except UnicodeDecodeError:
        is_text = False
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "c.yaml"
        p.write_bytes(b"name: x\n" + junk)
        rc, _out, err = _cli(["simulate", str(p), "--no-progress"], capsys)
    line = _one_line(err)
    assert rc == 2 and line.startswith("config error: ")
    if not is_text:
        assert "is not UTF-8 text" in line


@settings(max_examples=100, deadline=None)
@given(path=st.lists(st.sampled_from(["simulation", "dt", "ros", "a", "followers", "x"]),
                     min_size=1, max_size=3))
def test_a_key_given_twice_is_named(path: list[str]) -> None:
    doc = dict(RAW)
    node = doc
    for part in path[:-1]:
        node[part] = dict(node.get(part)) if isinstance(node.get(part), dict) else {}
        node = node[part]
    node[path[-1]] = 1
    text = yaml.safe_dump(doc, sort_keys=False)
    # repeat the innermost key right after itself
    indent = "  " * (len(path) - 1)
    line = f"{indent}{path[-1]}: 1\n"
    assert line in text
    text = text.replace(line, line + line, 1)
    with pytest.raises(ConfigError) as exc:
        parse_yaml(text, "c.yaml")
    dotted = ".".join(path)
    assert str(exc.value).startswith(f"{dotted}: given twice in one mapping"), exc.value


@pytest.mark.parametrize("kind", ["fifo", "directory", "device", "empty", "nul"])
def test_config_that_is_not_a_regular_text_file_never_blocks(tmp_path: Path, kind: str) -> None:
    if kind == "fifo":
        target = tmp_path / "fifo.yaml"
        os.mkfifo(target)
        word = "FIFO"
    elif kind == "directory":
        target, word = tmp_path, "directory"
    elif kind == "device":
        target, word = Path("/dev/zero"), "character device"
    elif kind == "empty":
        target, word = tmp_path / "e.yaml", "followers"
        target.write_text("")
    else:
        target, word = tmp_path / "n.yaml", "NUL"
        target.write_bytes(b"name: a\x00b\n")
    proc = subprocess.run([str(EXE), "simulate", str(target)], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2
    assert word in _one_line(proc.stderr)


# ----------------------------------------------------------------------------- overrides


@settings(max_examples=300, deadline=None)
@given(key=st.text(alphabet="abfilmnorstw0129[].=_ ", min_size=0, max_size=30),
       value=st.sampled_from(["1", "x", "[1, 2]", "{a: 1}", "", ".nan", "1e4", "[", "null"]))
def test_any_override_is_applied_or_one_config_error(key: str, value: str) -> None:
    _load([f"{key}={value}"])


def test_override_without_equals_and_with_empty_key(capsys: pytest.CaptureFixture[str]) -> None:
    for bad, rule in (("x", "key=value"), ("=3", "the key is empty")):
        rc, _, err = _cli(["simulate", str(PAPER), "--set", bad], capsys)
        line = _one_line(err)
        assert rc == 2 and line == f"config error: --set {bad}: an override must look like " \
            f"key=value" + (" (the key is empty)" if bad == "=3" else "")
        assert rule in line


# ----------------------------------------------------------------------------- flags


@pytest.mark.parametrize(("argv", "flag", "rule"), [
    (["report", "BAG", "--jobs", "0"], "--jobs", "[1, 256]"),
    (["report", "BAG", "--jobs", "-1"], "--jobs", "[1, 256]"),
    (["sweep", "CFG", "--out", "OUT", "--jobs", "0"], "--jobs", "[1, 256]"),
    (["sweep", "CFG", "--out", "OUT", "--scale", ","], "--scale", "empty item"),
    (["sweep", "CFG", "--out", "OUT", "--scale", "s1,,s2"], "--scale", "empty item"),
    (["sweep", "CFG", "--out", "OUT", "--modes", ","], "--modes", "empty item"),
    (["sweep", "CFG", "--out", "OUT", "--grid", ","], "--grid", "empty item"),
    (["sweep", "CFG", "--out", "OUT", "--grid", "1,inf"], "--grid", "finite and > 0"),
    (["sweep", "CFG", "--out", "OUT", "--steps", "0"], "--steps", ">= 1"),
    (["launch", "CFG", "--only", ","], "--only", "empty item"),
    (["launch", "CFG", "--only", "plant,"], "--only", "empty item"),
    (["bench", "--repeats", "0"], "--repeats", "[1, 100]"),
    (["discovery-server", "--port", "99999"], "--port", "[1, 65535]"),
    (["discovery-server", "--port", "0"], "--port", "[1, 65535]"),
    (["discovery-server", "--id", "300"], "--id", "[0, 255]"),
    (["discovery-server", "--address", "somewhere"], "--address", "IPv4"),
    (["simulate", "CFG", "--steps", "0"], "--steps", ">= 1"),
    (["simulate", "CFG", "--steps", "many"], "--steps", "integer"),
])
def test_flags_out_of_range_are_one_line(argv: list[str], flag: str, rule: str, tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    argv = [{"CFG": str(PAPER), "BAG": str(tmp_path), "OUT": str(tmp_path / "o")}.get(a, a)
            for a in argv]
    rc, _out, err = _cli(argv, capsys)
    line = _one_line(err)
    assert rc == 2 and line.startswith(f"config error: {flag} = "), line
    assert rule in line
    assert not (tmp_path / "o").exists()


def test_a_run_too_large_for_memory_is_refused_up_front(capsys: pytest.CaptureFixture[str],
                                                        tmp_path: Path) -> None:
    for cmd in (["simulate"], ["montecarlo", "--runs", "2", "--out", str(tmp_path / "mc")]):
        for argv in (["--set", "simulation.dt=1e-6", "--steps", str(10**15)],
                     ["--set", "simulation.duration=2e9"], ["--steps", "2e11"]):
            rc, out, err = _cli([cmd[0], str(PAPER), *cmd[1:], *argv, "--no-progress"],
                                capsys)
            line = _one_line(err)
            assert rc == 2 and out == ""
            assert "of memory" in line and "is available" in line, line
            assert line.split(":")[1].strip().startswith(("--steps", "simulation.duration"))
    assert not (tmp_path / "mc").exists()


# -- --steps applies before the config is validated (cli-messages)
def _short_paper(tmp_path: Path) -> Path:
    """The paper scenario with a 30-step horizon of its own."""
    p = tmp_path / "short.yaml"
    p.write_text(PAPER.read_text().replace("duration: 300.0", "duration: 0.3"))
    assert load_config(p).simulation.steps == 30
    return p


@pytest.mark.parametrize("cmd", ["simulate", "sweep", "montecarlo", "launch"])
def test_steps_applies_before_the_rules_that_depend_on_the_horizon(
        cmd: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A delay of 40 steps is refused for the file's own 30 steps, accepted with --steps 50,
    and refused naming the rule with --steps 35."""
    from auv_formation.cli import build_parser
    from auv_formation.cli_args import load_from_args

    cfg_file = _short_paper(tmp_path)
    for steps, ok in ((50, True), (35, False)):
        over = ["--set", "controller.link_delay_steps=40", "--steps", str(steps)]
        if cmd == "launch":  # no ROS graph here: the config the launch would run
            args = build_parser().parse_args(["launch", str(cfg_file), *over])
            try:
                cfg = load_from_args(args)
            except ConfigError as exc:
                assert not ok and str(exc).startswith("controller.link_delay_steps = 40: "
                                                      "must be < the run's 35 steps"), exc
            else:
                assert ok and cfg.simulation.steps == 50
                assert cfg.controller.link_delay_steps == 40
            continue
        extra = {"simulate": [], "sweep": ["--out", str(tmp_path / f"s{steps}"), "--modes",
                                           "time"],
                 "montecarlo": ["--runs", "1", "--out", str(tmp_path / f"m{steps}")]}[cmd]
        rc, _out, err = _cli([cmd, str(cfg_file), *over, *extra, "--no-progress"], capsys)
        if ok:
            assert rc == 0 and "config error" not in err, err
        else:
            assert rc == 2
            assert _one_line(err) == ("config error: controller.link_delay_steps = 40: must "
                                      "be < the run's 35 steps"), err


@settings(max_examples=200, deadline=None)
@given(n=st.integers(1, 10**30), form=st.sampled_from(["plain", "e", "E+", "dot"]))
def test_an_integer_flag_takes_exponent_notation_exactly(n: int, form: str) -> None:
    from auv_formation.cli_args import integer as _integer

    digits = str(n).rstrip("0") or "0"
    zeros = len(str(n)) - len(digits)
    text = {"plain": str(n), "e": f"{digits}e{zeros}", "E+": f"{digits}E+{zeros}",
            "dot": f"{digits[0]}.{digits[1:] or '0'}e{len(str(n)) - 1}"}[form]
    assert _integer("--steps", text) == n


@pytest.mark.parametrize("text", ["2.5", "1e-3", "nan", "inf", "-inf", "1e999999999", "x",
                                  "", "0x10", "3e4x"])
def test_an_integer_flag_refuses_what_is_not_a_whole_number(text: str) -> None:
    from auv_formation.cli_args import integer as _integer

    with pytest.raises(ConfigError, match=r"^--steps = .*: must be an integer"):
        _integer("--steps", text)


# ----------------------------------------------------------------------------- outputs


def test_output_paths_are_checked_before_the_work(tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    a_file = tmp_path / "file"
    a_file.write_text("x")
    a_dir = tmp_path / "dir"
    a_dir.mkdir()
    bag = tmp_path / "nobag"
    cases = [
        (["simulate", str(PAPER), "--summary-json", str(a_dir)], "--summary-json",
         "is a directory"),
        (["simulate", str(PAPER), "--summary-json", str(a_file / "s.json")], "--summary-json",
         "is a file, not a directory"),
        (["count", str(bag), "--json", str(a_dir)], "--json", "is a directory"),
        (["count", str(bag), "--json", str(a_file / "x" / "c.json")], "--json",
         "is a file"),
        (["report", str(bag), "--out", str(a_file)], "--out", "not a directory"),
        (["sweep", str(PAPER), "--out", str(a_file)], "--out", "not a directory"),
        (["launch", str(PAPER), "--bag", str(a_file / "b")], "--bag", "is a file"),
        (["launch", str(PAPER), "--bag", str(a_dir)], "--bag", "already exists"),
        (["launch", str(PAPER), "--bag", str(tmp_path / "b"), "--count-json", str(a_dir)],
         "--count-json", "is a directory"),
        (["bench", "--json", str(a_dir)], "--json", "is a directory"),
    ]
    for argv, flag, rule in cases:
        rc, out, err = _cli(argv, capsys)
        line = _one_line(err)
        assert rc == 2 and out == "", (argv, out)  # nothing ran: no table, no counts
        assert line.startswith(f"config error: {flag} = ") and rule in line, line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dir", "file"]


# ----------------------------------------------------------------------------- runs


# gains within their range whose first step diverges (1e308 values are refused by the config)
@pytest.mark.parametrize("override", ["controller.c2=1e6", "controller.b2=1e6"])
def test_a_run_that_stops_at_step_0_says_why_and_exits_1(
        override: str, tmp_path: Path) -> None:
    summary = tmp_path / "s.json"
    proc = subprocess.run([str(EXE), "simulate", str(PAPER), "--set", override,
                           "--summary-json", str(summary), "--no-progress"],
                          capture_output=True, text=True, timeout=540)  # it may compile first
    assert proc.returncode == 1, proc.stderr
    line = _one_line(proc.stderr)
    assert line.startswith("run stopped at step 0: ") and len(line) > 30
    assert "0 of 30000 steps" in proc.stdout
    doc = yaml.safe_load(summary.read_text())
    assert doc["steps"] == 0 and doc["followers"] == [] and doc["stop_reason"]


# ----------------------------------------------------------------------------- bags


def test_count_and_report_on_files_that_are_not_mcap(tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]
                                                      ) -> None:
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"garbage\n")
    bag = tmp_path / "bag"
    bag.mkdir()
    (bag / "bag_0.mcap").write_bytes(b"\x89MCAP0\r\n" + b"\x00" * 5)  # magic, then nothing
    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / "empty_0.mcap").write_bytes(b"")
    for argv, words in (
        (["count", str(junk)], "is not an MCAP file"),
        (["count", str(bag)], "auv-formation recover"),
        (["count", str(empty)], "is not an MCAP file (it is empty)"),
        (["count", str(PAPER.parent)], "need exactly 1"),
        (["report", str(junk), "--out", str(tmp_path / "r")], "is not an MCAP file"),
    ):
        rc, _, err = _cli(argv, capsys)
        line = [x for x in err.splitlines() if x.strip()][-1]
        assert rc == 2 and "Traceback" not in err and words in line, err
    assert not (tmp_path / "r").exists()


def test_a_fifo_among_bag_files_never_blocks(tmp_path: Path) -> None:
    bag = tmp_path / "b"
    bag.mkdir()
    os.mkfifo(bag / "b_0.mcap")
    for cmd in ("count", "recover", "report"):
        proc = subprocess.run([str(EXE), cmd, str(bag)], capture_output=True, text=True,
                              timeout=60)
        assert proc.returncode == 2
        assert "not regular files" in proc.stderr.strip().splitlines()[-1]
    os.mkfifo(tmp_path / "f.mcap")
    proc = subprocess.run([str(EXE), "count", str(tmp_path / "f.mcap")], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 2 and "is not a bag" in _one_line(proc.stderr)


def test_a_sweep_whose_runs_stop_at_step_0_says_why_before_sweeping(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc, _, err = _cli(["sweep", str(PAPER), "--out", str(tmp_path / "s"), "--steps", "20",
                       "--set", "controller.c2=1e6", "--no-progress"], capsys)
    assert rc == 1
    assert _one_line(err).startswith("sweep: runs would stop at step 0, with no step to take "
                                     "metrics of: trigger switching: ")
    assert not (tmp_path / "s").exists()


@pytest.mark.parametrize("value", ["abc", "300", "233", "-1", "1.5", "0x10", "1_0"])
def test_a_bad_ros_domain_id_is_one_line_before_any_node_starts(value: str,
                                                                tmp_path: Path) -> None:
    env = dict(os.environ, ROS_DOMAIN_ID=value)
    for args in (["launch", str(PAPER), "--steps", "5", "--composed",
                  "--bag", str(tmp_path / "b")], ):
        proc = subprocess.run([str(EXE), *args], capture_output=True, text=True, env=env,
                              timeout=120)
        assert proc.returncode == 2, proc.stderr
        assert proc.stderr.strip().splitlines()[-1] == (
            f"config error: ROS_DOMAIN_ID = {value!r}: must be an integer in [0, 232] "
            "(environment variable; Fast DDS computes its UDP ports from it)")
        assert not (tmp_path / "b").exists()
    node = subprocess.run([str(EXE.parent / "auv-plant"), "--config", str(PAPER)],
                          capture_output=True, text=True, env=env, timeout=120)
    assert node.returncode == 2 and "Traceback" not in node.stderr


@given(st.text(max_size=6) | st.integers(-10**6, 10**6).map(str)
       | st.sampled_from(["1_0", "٣", "²", " 7 ", "232", "233"]))
@settings(max_examples=200, deadline=None)
def test_ros_domain_id_rule_accepts_exactly_the_integers_fast_dds_can_use(raw: str) -> None:
    from auv_formation.ros.entry import MAX_DOMAIN_ID, check_ros_environment

    s = raw.strip()
    ok = s == "" or (set(s) <= set("0123456789") and int(s) <= MAX_DOMAIN_ID)
    try:
        check_ros_environment({"ROS_DOMAIN_ID": raw})
    except ConfigError:
        assert not ok
    else:
        assert ok


@pytest.mark.parametrize("cmd", [["montecarlo", "--runs", "2"], ["simulate", "--seed", "3"]])
def test_a_margin_that_leaves_no_initial_error_names_margin(
        cmd: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--margin just below 1 passes its range check, but no admissible initial error is left:
    the line names --margin and its rule (it used to name a derived followers[0].kappa1)."""
    out = ["--out", str(tmp_path / "mc")] if cmd[0] == "montecarlo" else []
    rc, stdout, err = _cli([cmd[0], str(PAPER), *cmd[1:], *out, "--margin", "0.99999",
                            "--steps", "10", "--no-progress"], capsys)
    line = _one_line(err)
    assert rc == 2 and stdout == ""
    assert line.startswith("config error: --margin = 0.99999: must leave room for an "
                           "initial error"), line
    assert not (tmp_path / "mc").exists()


# ---------------------------------------------------------------------- ROS arguments, env


@pytest.mark.parametrize("ros_args", [["-r", "pose:="], ["-r", "wrench:=123bad"], ["--bogus"],
                                      ["-p"], ["--log-level", "x:=nope"]])
def test_malformed_ros_args_on_a_node_entry_point_are_one_line(ros_args: list[str]) -> None:
    proc = subprocess.run([str(EXE.parent / "auv-controller"), "--config", str(PAPER),
                           "--follower", "auv1", "--clock", "wall", "--ros-args", *ros_args],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    line = _one_line(proc.stderr)  # not rclpy's traceback, nor rcl's own log line
    assert line.startswith(f"config error: --ros-args = {' '.join(ros_args)!r}: refused by "
                           "rcl: "), line
    assert ", at /" not in line and "error not set" not in line


BAD_SERVERS = ["notanaddress", "1.2.3.4:99999", "1.2.3.4:abc", ";;", "tcp://1.2.3.4:11811",
               "300.1.1.1:11811", "::1:11811", "1.2.3.4:0"]


@pytest.mark.parametrize("value", BAD_SERVERS)
def test_a_malformed_discovery_server_is_one_line_before_any_node_starts(
        value: str, tmp_path: Path) -> None:
    """Fast DDS would print seven coloured errors per process and then never discover."""
    env = dict(os.environ, ROS_DISCOVERY_SERVER=value)
    node = subprocess.run([str(EXE.parent / "auv-plant"), "--config", str(PAPER)],
                          capture_output=True, text=True, env=env, timeout=120)
    assert node.returncode == 2, node.stderr
    line = _one_line(node.stderr)
    assert line.startswith(f"config error: ROS_DISCOVERY_SERVER = {value!r}: must be servers "
                           "separated by ';'"), line
    proc = subprocess.run([str(EXE), "launch", str(PAPER), "--steps", "5", "--composed",
                           "--bag", str(tmp_path / "b")], capture_output=True, text=True,
                          env=env, timeout=120)
    assert proc.returncode == 2 and proc.stderr.strip().splitlines()[-1] == line
    assert "Traceback" not in proc.stderr and not (tmp_path / "b").exists()


@pytest.mark.parametrize("value", ["127.0.0.1:11811", "localhost:11811", "[::1]:11811",
                                   "10.0.0.1", "1.2.3.4;", ";10.0.0.1:11811",
                                   "TCPv4:[127.0.0.1]:42100", "UDPv4:127.0.0.1:11811",
                                   "192.168.1.10:11811;192.168.1.11:11812"])
def test_a_well_formed_discovery_server_is_accepted(value: str) -> None:
    from auv_formation.ros.entry import check_discovery_server

    check_discovery_server(value)


def test_no_count_with_a_count_json_is_refused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    """It used to write nothing, silently. (Relative paths: a value over 80 characters is
    shortened with "..." in the message, and a worker's tmp_path can be that long.)"""
    monkeypatch.chdir(tmp_path)
    rc = main(["launch", str(PAPER), "--steps", "5", "--composed", "--bag", "b",
               "--no-count", "--count-json", "c.json"])
    assert rc == 2
    err = capsys.readouterr().err
    assert _one_line(err) == ("config error: --count-json = 'c.json': cannot "
                              "be written with --no-count (it is the count's report); drop "
                              "one of the two")
    assert not (tmp_path / "b").exists() and not (tmp_path / "c.json").exists()


def test_the_smallest_input_watchdog_is_ten_steps_when_a_step_is_long() -> None:
    """ros.input_watchdog >= max(0.5 s, 10 dt): silence is counted in the plant's steps, and a
    live controller's acknowledgement may trail the plant by a few of them."""
    base = ["simulation.dt=0.1", "simulation.duration=30.0"]
    with pytest.raises(ConfigError, match=r"ros.input_watchdog = 0.9: must be 0 \(off\) or "
                                          r">= 1 s \(max\(0.5 s, 10 dt\)\)"):
        load_config(PAPER, [*base, "ros.input_watchdog=0.9"])
    assert load_config(PAPER, [*base, "ros.input_watchdog=1.0"]).ros.input_watchdog == 1.0
    assert load_config(PAPER, ["ros.input_watchdog=0.5"]).ros.input_watchdog == 0.5
    assert load_config(PAPER, ["ros.input_watchdog=0"]).ros.input_watchdog == 0
