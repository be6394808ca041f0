"""Fuzz of the command line: every subcommand with one invalid value among valid ones.

Hypothesis picks a subcommand, one of its options and a value that option must refuse (out of its
range, NaN or infinity, text for a number, an unknown choice or key, an empty path, a wrong
suffix); the other options get valid values. The command runs in-process (``main(argv)``, nothing
stubbed: the commands check everything before any work) under a time limit. Any exit code other
than 2, a traceback, more than one line on stderr, or a call that outlasts the limit fails the
test. A few valid, fast calls (``--help``, ``--version``, ``trim``) must succeed.
"""

from __future__ import annotations

import importlib.util
import math
import os
import signal
from collections.abc import Callable

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from benchmarks.cli import main

ENV = "LuChallenge1-v0"
TIME_LIMIT_S = 60
HAS_SB3 = importlib.util.find_spec("stable_baselines3") is not None
HAS_CASADI = importlib.util.find_spec("casadi") is not None
COUNTS = {"attempts": 0, "tracebacks": 0, "hangs": 0, "accepted": 0}

TEXT = st.sampled_from(["abc", "", " ", "1,5", "0x", "[]", "{}", "none", "1e", "--", "✈"])
NONFINITE = st.sampled_from(["nan", "inf", "-inf", "1e400", "-1e400", "NaN"])


def floats_outside(low: float, high: float, low_open: bool = False) -> st.SearchStrategy[str]:
    """Text of floats outside ``[low, high]`` (``(low, high]`` if ``low_open``), non-finite
    values, and text that is not a number."""
    below = st.floats(
        max_value=low, exclude_max=not low_open, allow_nan=False, allow_infinity=False
    )
    above = st.floats(min_value=high, exclude_min=True, allow_nan=False, allow_infinity=False)
    return st.one_of(below.map(repr), above.map(repr), NONFINITE, TEXT)


def ints_outside(low: int, high: int | None = None) -> st.SearchStrategy[str]:
    """Text of integers outside ``[low, high]``, floats, and text."""
    parts = [st.integers(max_value=low - 1).map(str), TEXT, st.sampled_from(["1.5", "1e3", "nan"])]
    if high is not None:
        parts.append(st.integers(min_value=high + 1).map(str))
    return st.one_of(*parts)


def words(allowed: tuple[str, ...]) -> st.SearchStrategy[str]:
    """Text that is none of ``allowed``."""
    return st.text(min_size=0, max_size=12).filter(lambda s: s not in allowed)


BAD_PATH = st.sampled_from(["", " "])
BAD_FIGURE = st.sampled_from(["x.txt", "plot", "a.csv", "", "f.png/", "dir/"])
SEED = ints_outside(0, 2**32 - 1)

# subcommand -> (valid arguments, {option: strategy of values it must refuse})
SPECS: dict[str, tuple[list[str], dict[str, st.SearchStrategy[str]]]] = {
    "trim": (
        ["--altitude-ft=9800", "--mach=0.5"],
        {"--altitude-ft": floats_outside(0.0, 80000.0), "--mach": floats_outside(0.05, 2.5)},
    ),
    "fly": (
        [ENV, "--policy=trim-hold", "--control-dt-s=0.5"],
        {
            "--seed": SEED,
            "--control-dt-s": floats_outside(0.001, 1.0),
            "--aero-scale": floats_outside(0.3, 2.0),
            "--wind": st.text(max_size=12).filter(
                lambda s: s.lower() not in ("paper", "none", "off")
            ),
            "--perturb": st.one_of(
                st.sampled_from(["speed=1", "velocity_fps", "=1", "q_deg_s=1e9", "alpha_deg=x"]),
                floats_outside(-400.0, 400.0).map(lambda v: f"velocity_fps={v}"),
            ),
            "--env-arg": st.sampled_from(["foo=1", "task=two", "control_dt_s=0.1", "x"]),
            "--plot": BAD_FIGURE,
            "--policy": st.sampled_from(["no-such", ":x", "json:", "os:path", "missing.zip"]),
        },
    ),
    "bench": (
        ["--quick", "--seconds=0.1"],
        {
            "--seconds": floats_outside(0.0, 600.0, low_open=True),
            "--env-id": st.sampled_from(["CartPole-v1", "Pendulum-v1", "LuNothing-v0", ""]),
            "--out": BAD_PATH,
        },
    ),
    "montecarlo": (
        ["--n=4"],
        {
            "--n": st.one_of(ints_outside(1), st.integers(min_value=10**10).map(str)),
            "--seed": SEED,
            "--out": BAD_PATH,
            "--policy": words(("lu1", "lu2", "lu3", "lu3-qp")),
        },
    ),
    "leaderboard": (
        ["--entries", "lu3", "--suites", "challenge", "--max-cases=1", "--no-figures"],
        {
            "--mc-n": ints_outside(1, 100_000),
            "--max-cases": ints_outside(1),
            "--workers": ints_outside(1, 64),
            "--seed": SEED,
            "--out": BAD_PATH,
            "--policy": st.sampled_from(["no-such", "no_module_xyz:thing", "missing.zip"]),
        },
    ),
    "reproduce": (
        ["--quick"],
        {
            "--workers": ints_outside(1, 64),
            "--control-dt-s": floats_outside(0.001, 0.1),
            "--out": BAD_PATH,
        },
    ),
    "envelope": ([], {}),
}
if HAS_CASADI:
    SPECS["trajopt"] = (
        ["--quiet"],
        {
            "--throttle-max-deg": floats_outside(20.0, 135.0, low_open=True),
            "--intervals": ints_outside(10, 1000),
            "--target-altitude-ft": floats_outside(5000.0, 55000.0),
            "--plot": BAD_FIGURE,
            "--problem": words(("climb", "bryson-f4")),
        },
    )
    SPECS["oracle"] = (
        [ENV, "--intervals=20"],
        {
            "--intervals": ints_outside(4, 5000),
            "--coarse-intervals": ints_outside(4, 5000),
            "--mach-limit": st.one_of(
                floats_outside(0.0, 1.0, low_open=True).filter(
                    lambda v: v.strip().lower() != "none"
                ),
                st.just("1.0"),
            ),
            "--plot": BAD_FIGURE,
            "--out": BAD_PATH,
            "--env-arg": st.sampled_from(["foo=1", "mach0=5", "x"]),
        },
    )
if HAS_SB3:
    SPECS["train"] = (
        ["--algo=ppo", f"--env={ENV}", "--timesteps=16", "--no-progress", "--no-tensorboard"],
        {
            "--algo": words(("ppo", "sac", "td3")),
            "--env": st.sampled_from(["CartPole-v1", "LuNothing-v0", "", ",", f"{ENV},x"]),
            "--timesteps": ints_outside(1),
            "--seed": SEED,
            "--n-envs": ints_outside(1),
            "--control-dt-s": floats_outside(0.001, 1.0),
            "--verbose": ints_outside(0, 2),
            "--vectorization": words(("auto", "native", "dummy")),
            "--hp": st.one_of(
                st.sampled_from(["frobnicate=1", "x", "=1", "gamma=2", "seed=1", "{bad"]),
                floats_outside(0.0, 1.0).map(lambda v: f"gamma={v}"),
                NONFINITE.map(lambda v: f"learning_rate={v}"),
                TEXT.filter(lambda t: t.strip() not in ("",)).map(lambda v: f"n_steps={v}"),
            ),
            "--run-name": st.sampled_from(["a/b", "a b", "x;y", ""]),
        },
    )
    SPECS["sweep"] = (
        ["--algo=ppo", "--seeds=0", "--timesteps=16"],
        {
            "--algo": st.sampled_from(["dqn", "", "ppo,x", ","]),
            "--seeds": st.sampled_from(["x", "", "3-1", "-1", "0,,1"]),
            "--env": st.sampled_from(["CartPole-v1", "LuNothing-v0", ""]),
            "--timesteps": st.sampled_from(["-5", "x", "1.5"]),
            "--eval-mc-n": st.sampled_from(["0", "-1", "1000000", "x"]),
            "--eval-max-cases": ints_outside(1),
            "--cpus-per-trial": ints_outside(1),
            "--out": BAD_PATH,
            "--grid": st.sampled_from(["x", "gamma", "gamma=1"]),
        },
    )


class Hang(Exception):
    """A call outlasted the time limit."""


def _call(argv: list[str], capsys) -> tuple[int, str]:
    """``main(argv)`` under a time limit; (exit code, stderr). Counts tracebacks and hangs."""

    def alarm(signum, frame):
        raise Hang(" ".join(argv))

    COUNTS["attempts"] += 1
    previous = signal.signal(signal.SIGALRM, alarm)
    signal.alarm(TIME_LIMIT_S)
    capsys.readouterr()
    try:
        code = main(argv)
    except SystemExit as exc:
        code = int(exc.code or 0) if not isinstance(exc.code, str) else 2
    except Hang:
        COUNTS["hangs"] += 1
        raise
    except BaseException:
        COUNTS["tracebacks"] += 1
        raise
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    err = capsys.readouterr().err
    if "Traceback" in err:
        COUNTS["tracebacks"] += 1
    return code, err


@pytest.fixture(scope="module", autouse=True)
def report():
    yield
    print(
        f"\ncli fuzz: {COUNTS['attempts']} attempts, {COUNTS['tracebacks']} tracebacks, "
        f"{COUNTS['hangs']} hangs, {COUNTS['accepted']} invalid values accepted"
    )


@pytest.fixture(autouse=True)
def _quiet_cwd(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # a value that slipped through writes nothing into the checkout
    monkeypatch.delenv("LUCONTROL_DEBUG", raising=False)


def _invalid_argv(data) -> list[str]:
    commands = [c for c, (_, bad) in SPECS.items() if bad]
    command = data.draw(st.sampled_from(commands), label="command")
    valid, bad = SPECS[command]
    option = data.draw(st.sampled_from(sorted(bad)), label="option")
    value = data.draw(bad[option], label="value")
    kept = [a for a in valid if not a.startswith(option + "=")]
    if option == "--policy" and command == "fly":
        kept = [a for a in kept if not a.startswith("--policy")]
    return [command, *kept, f"{option}={value}"]


@settings(
    max_examples=int(os.environ.get("LUCONTROL_FUZZ_EXAMPLES", "100")),
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
    database=None,
)
@given(data=st.data())
def test_an_invalid_value_is_refused_in_one_line(data, capsys):
    argv = _invalid_argv(data)
    code, err = _call(argv, capsys)
    if code == 0:
        COUNTS["accepted"] += 1
    lines = err.strip().splitlines()
    assert code == 2, (argv, code, err[-1500:])
    assert "Traceback" not in err, (argv, err[-1500:])
    assert len(lines) == 1 and lines[0].startswith("lucontrol"), (argv, err[-1500:])


@settings(max_examples=40, deadline=None, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])  # fmt: skip
@given(
    command=st.sampled_from(sorted(SPECS)),
    junk=st.text(alphabet="abcdefghijklmnopqrstuvwxyz0123456789-_", min_size=1, max_size=10),
)
def test_an_unknown_option_is_refused_in_one_line(command, junk, capsys):
    argv = [command, *SPECS[command][0], f"--zz{junk.strip('=')}=1"]
    code, err = _call(argv, capsys)
    assert code == 2 and "Traceback" not in err, (argv, err[-1500:])
    assert len(err.strip().splitlines()) == 1, err


VALID: list[tuple[list[str], Callable[[int, str], bool]]] = [
    (["--version"], lambda code, err: code == 0),
    *[([c, "--help"], lambda code, err: code == 0) for c in SPECS],
]


@pytest.mark.parametrize(
    ("argv", "ok"), VALID, ids=lambda v: " ".join(v) if isinstance(v, list) else ""
)
def test_valid_fast_calls_succeed(argv, ok, capsys):
    code, err = _call(argv, capsys)
    assert ok(code, err) and "Traceback" not in err, (argv, code, err)


@settings(max_examples=15, deadline=None, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])  # fmt: skip
@given(
    altitude_ft=st.floats(0.0, 80000.0),
    mach=st.floats(0.05, 2.5),
)
def test_valid_trim_answers_with_a_trim_or_a_reason(altitude_ft, mach, capsys):
    code, err = _call(["trim", f"--altitude-ft={altitude_ft!r}", f"--mach={mach!r}"], capsys)
    assert code in (0, 1) and "Traceback" not in err, err
    assert (code == 0) == (err.strip() == ""), err
    assert not math.isnan(altitude_ft)
