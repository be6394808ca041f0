"""The ways users broke the tools, each answered the way the README promises.

Every bad value on the command line gets one line on stderr and exit code 2 (never a traceback,
never exit 0, never an endless loop), checked before any work; a failed reset or step leaves the
env usable; numbers that depend on a choice are printed with it; output folders are written as one
set. The command line is called in-process (``benchmarks.cli.main``), each call a real run of
the command up to the point where it refuses.
"""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import time
import zipfile
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

import lucontrol_env  # noqa: F401 - registers the ids
from benchmarks.cli import main

ENV = "LuChallenge1-v0"
HAS_SB3 = importlib.util.find_spec("stable_baselines3") is not None
HAS_CASADI = importlib.util.find_spec("casadi") is not None
needs_sb3 = pytest.mark.skipif(not HAS_SB3, reason="needs the [rl] extra")


def run(argv: list[str], capsys) -> tuple[int, str, str]:
    """``main(argv)`` as the console script runs it: (exit code, stdout, stderr)."""
    os.environ.pop("LUCONTROL_DEBUG", None)
    capsys.readouterr()
    try:
        code = main(argv)
    except SystemExit as exc:
        code = int(exc.code or 0)
    out = capsys.readouterr()
    return code, out.out, out.err


def refused(argv: list[str], capsys, fragment: str, budget_s: float = 60.0) -> str:
    """Assert ``argv`` is refused in one line naming ``fragment``, fast; return the line."""
    start = time.perf_counter()
    code, _, err = run(argv, capsys)
    lines = err.strip().splitlines()
    assert code == 2, (code, err[-2000:])
    assert "Traceback" not in err
    assert len(lines) == 1, err
    assert fragment in lines[0], lines[0]
    assert time.perf_counter() - start < budget_s, "refused only after doing work"
    return lines[0]


# ------------------------------------------------------------------ train: hyperparameter files
HP_FILES = {
    "syntax error": ("LuChallenge1-v0: [\n", "not valid YAML (line 2"),
    "a scalar file": ("3\n", "must map env ids to entries"),
    "a scalar entry": ("LuChallenge1-v0: 5\n", "must be a mapping of hyperparameters"),
    "no n_timesteps": ("LuChallenge1-v0:\n  policy: MlpPolicy\n", "no n_timesteps"),
    "an unknown key": (
        "LuChallenge1-v0:\n  n_timesteps: 100\n  policy: MlpPolicy\n  frobnicate: 1\n",
        "unknown hyperparameter 'frobnicate' for ppo; allowed:",
    ),
    "a broken policy_kwargs": (
        'LuChallenge1-v0:\n  n_timesteps: 100\n  policy: MlpPolicy\n  policy_kwargs: "dict(x=[1"\n',
        "policy_kwargs",
    ),
}
TRAIN = ["train", "--algo", "ppo", "--env", ENV, "--no-progress", "--no-tensorboard"]


@needs_sb3
@pytest.mark.parametrize("case", list(HP_FILES))
def test_broken_hyperparameter_file(case, tmp_path, capsys):
    text, fragment = HP_FILES[case]
    (tmp_path / "hp.yml").write_text(text)
    argv = [*TRAIN, "--out", str(tmp_path / "runs"), "--hyperparams", str(tmp_path / "hp.yml")]
    refused(argv, capsys, fragment)
    assert not list((tmp_path / "runs").glob("*")), "a refused run left a folder"


@needs_sb3
@pytest.mark.parametrize(
    ("hp", "fragment"),
    [
        ("frobnicate=1", "unknown hyperparameter 'frobnicate'"),
        ("learning_rate=abc", "learning_rate must be a number; got 'abc'"),
        ("gamma=nan", "gamma must be finite"),
        ("gamma=1.5", "gamma must be within [0, 1]"),
        ("seed=3", "use --seed"),
        ("learning_rate", "KEY=VALUE"),
        ('{"learning_rate": }', "learning_rate must be a number; got None"),
        ('{"learning_rate": [1e-4', "not a JSON or YAML mapping"),
    ],
)
def test_bad_hp_override(hp, fragment, tmp_path, capsys):
    argv = [*TRAIN, "--out", str(tmp_path), "--timesteps", "16", "--hp", hp]
    refused(argv, capsys, fragment)


@needs_sb3
def test_sac_negative_buffer_is_refused(tmp_path, capsys):
    argv = ["train", "--algo", "sac", "--env", ENV, "--out", str(tmp_path), "--timesteps", "16"]
    refused([*argv, "--hp", "buffer_size=-1"], capsys, "buffer_size must be within [1, inf)")


TINY_PPO = ["--n-envs", "1", "--timesteps", "16", "--eval-freq", "0", "--checkpoint-freq", "0"]
TINY_PPO += ["--hp", "n_steps=16", "--hp", "batch_size=16", "--hp", "n_epochs=1"]


@needs_sb3
@pytest.mark.parametrize("form", ["learning_rate=1e-4", '{"learning_rate": 1e-4}'])
def test_hp_learning_rate_1e_4_simply_works(form, tmp_path, capsys):
    """Both spellings train to the end, and the saved model loads with that learning rate."""
    from stable_baselines3 import PPO

    argv = [*TRAIN, "--out", str(tmp_path), "--run-name", "r", *TINY_PPO, "--hp", form]
    code, out, err = run(argv, capsys)
    assert code == 0, err[-2000:]
    assert "trained ppo" in out
    model = PPO.load(tmp_path / "r" / "model.zip", device="cpu")
    assert model.learning_rate == pytest.approx(1e-4)
    assert json.loads((tmp_path / "r" / "model.json").read_text())["hyperparams"]


@needs_sb3
def test_a_train_that_fails_at_the_start_leaves_no_run_folder(tmp_path, capsys):
    """SB3 itself refuses the policy name: the error is one line and no folder stays behind."""
    argv = [*TRAIN, "--out", str(tmp_path), *TINY_PPO, "--hp", "policy=NoSuchPolicy"]
    code, _, err = run(argv, capsys)
    assert code == 2 and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert list(tmp_path.iterdir()) == []


@needs_sb3
def test_resume_finds_the_checkpoint_a_kill_cut_short(tmp_path, capsys):
    """A SAC run killed while writing its replay buffer (latest.json not yet updated, a .tmp
    buffer left) resumes from the model and statistics it did write, and trains to the end."""
    sac = ["train", "--algo", "sac", "--env", ENV, "--out", str(tmp_path), "--run-name", "s"]
    sac += ["--no-progress", "--no-tensorboard", "--n-envs", "1", "--eval-freq", "0"]
    sac += ["--hp", "learning_starts=0", "--hp", "batch_size=8", "--hp", "buffer_size=500"]
    sac += ["--hp", "policy_kwargs=dict(net_arch=[8])", "--hp", "gradient_steps=1"]
    code, _, err = run([*sac, "--timesteps", "24", "--checkpoint-freq", "12"], capsys)
    assert code == 0, err[-2000:]
    ckpt = tmp_path / "s" / "checkpoints"
    steps = json.loads((ckpt / "latest.json").read_text())["timesteps"]
    # What a kill during the buffer write of checkpoint `steps` leaves:
    (ckpt / "latest.json").unlink()
    buffer = ckpt / f"ckpt_{steps}_replay_buffer.pkl"
    buffer.rename(ckpt / f".{buffer.name}.tmp")
    code, out, err = run([*sac, "--timesteps", "36", "--resume"], capsys)
    assert code == 0, err[-2000:]
    assert f"from ckpt_{steps}.zip" in err and "replay buffer" in err
    assert json.loads((tmp_path / "s" / "model.json").read_text())["timesteps"] >= 36
    assert not list(ckpt.glob(".*.tmp")), "the stale temporary buffer was not cleaned up"


# ------------------------------------------------------------------ fly: saved models
@pytest.fixture(scope="module")
def model_dir(tmp_path_factory):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO

    d = tmp_path_factory.mktemp("models")
    small = {"n_steps": 16, "batch_size": 16, "device": "cpu", "policy_kwargs": {"net_arch": [8]}}
    PPO("MlpPolicy", gym.make(ENV, control_dt_s=0.5), **small).save(d / "good.zip")
    with zipfile.ZipFile(d / "good.zip") as zin, zipfile.ZipFile(d / "data_list.zip", "w") as z:
        for item in zin.infolist():
            z.writestr(item, b"[1, 2]" if item.filename == "data" else zin.read(item.filename))
    for name, meta in {
        "meta_list": [1, 2],
        "transform_text": {"action_transform": "incremental"},
        "gain_text": {"action_transform": {"kind": "incremental", "gain": "big"}},
    }.items():
        shutil.copy(d / "good.zip", d / f"{name}.zip")
        (d / f"{name}.json").write_text(json.dumps(meta))
    return d


@needs_sb3
@pytest.mark.parametrize(
    ("name", "fragment"),
    [
        ("data_list", "'data' entry is a JSON list"),
        ("meta_list", "must hold a JSON object of metadata"),
        ("transform_text", "unknown action_transform 'incremental'"),
        ("gain_text", "gain must be a number"),
    ],
)
def test_broken_model_metadata_is_one_line(model_dir, name, fragment, capsys):
    argv = ["fly", ENV, "--policy", str(model_dir / f"{name}.zip"), "--control-dt-s", "0.5"]
    refused(argv, capsys, fragment)


# ------------------------------------------------------------------ the other commands
@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["montecarlo", "--n", "100000000000"], "GB"),
        (["montecarlo", "--n", "10", "--out", ""], "--out must name a folder"),
        (["montecarlo", "--n", "10", "--seed", "-1"], "--seed"),
        (["bench", "--env-id", "CartPole-v1", "--quick"], "not a LuControl env"),
        (["bench", "--seconds", "nan"], "--seconds must be within"),
        (["bench", "--seconds", "inf"], "--seconds must be within"),
        (["leaderboard", "--mc-n", "1000000000000"], "--mc-n must be within"),
        (["leaderboard", "--mc-n", "0"], "--mc-n must be within"),
        (["leaderboard", "--max-cases", "0"], "--max-cases must be at least 1"),
        (["leaderboard", "--max-cases", "-1"], "--max-cases must be at least 1"),
        (["leaderboard", "--workers", "0"], "--workers"),
        (["reproduce", "--control-dt-s", "nan"], "--control-dt-s"),
        (["fly", ENV, "--policy", "lu3", "--plot", "x.txt"], "must end in an image format"),
        (["fly", ENV, "--policy", "lu3", "--plot", ""], "--plot must name a file"),
    ],
    ids=lambda v: " ".join(v) if isinstance(v, list) else None,
)
def test_command_refuses_in_one_line_before_any_work(argv, fragment, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # nothing may be written where the user stands
    refused(argv, capsys, fragment, budget_s=30.0)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("command", ["reproduce", "leaderboard", "montecarlo"])
def test_out_that_is_a_file_or_unwritable_is_refused_before_any_work(command, tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    refused([command, "--out", str(blocker)], capsys, "is a file", budget_s=30.0)
    refused([command, "--out", str(blocker / "sub")], capsys, "cannot create", budget_s=30.0)
    other = tmp_path / "someone_elses"
    other.mkdir()
    (other / "notes.txt").write_text("keep me")
    refused([command, "--out", str(other)], capsys, "not a previous output", budget_s=30.0)
    assert (other / "notes.txt").read_text() == "keep me"


@pytest.mark.skipif(not HAS_CASADI, reason="needs the [trajopt] extra")
@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--throttle-max-deg", "nan"], "--throttle-max-deg must be within"),
        (["--throttle-max-deg", "500"], "--throttle-max-deg must be within"),
        (["--intervals", "0"], "--intervals"),
        (["--plot", "climb.txt"], "image format"),
    ],
)
def test_trajopt_refuses_before_the_optimiser(args, fragment, capsys):
    refused(["trajopt", *args], capsys, fragment, budget_s=20.0)


def test_trajopt_out_that_is_a_folder_is_refused_at_once(tmp_path, capsys):
    if not HAS_CASADI:
        pytest.skip("needs the [trajopt] extra")
    refused(["trajopt", "--out", str(tmp_path)], capsys, "is a folder", budget_s=20.0)


def test_infeasible_trim_says_why_on_stderr(capsys):
    code, out, err = run(["trim", "--altitude-ft", "60000", "--mach", "0.3"], capsys)
    assert code == 1
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("lucontrol trim: no trimmed level flight")
    assert "feasible: no" in out


# ------------------------------------------------------------------ the env
def test_big_endian_action_flies_like_the_native_one():
    native, swapped = gym.make(ENV), gym.make(ENV)
    native.reset(seed=0)
    swapped.reset(seed=0)
    a = np.array([0.1, -0.2])
    for _ in range(5):
        o1, r1, *_ = native.step(a.astype("<f8"))
        o2, r2, *_ = swapped.step(a.astype(">f8"))
        np.testing.assert_array_equal(o1, o2)
        assert r1 == r2
    vec = gym.make_vec(ENV, num_envs=2, vectorization_mode="vector_entry_point")
    vec.reset(seed=0)
    obs, *_ = vec.step(np.zeros((2, 2), dtype=">f4"))
    assert np.all(np.isfinite(obs))


def _climb_or_challenge() -> str:
    try:
        gym.make("LuClimb-v0")
        return "LuClimb-v0"
    except Exception:  # noqa: BLE001 - the climb reference may be missing or being rebuilt
        return ENV


def test_a_failed_first_reset_leaves_the_env_usable():
    env = gym.make(_climb_or_challenge())
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(options={"gravity": 0})
    with pytest.raises(RuntimeError, match=r"call reset\(\)"):
        env.step(np.zeros(2, dtype=np.float32))
    env.reset(seed=0)
    _, reward, terminated, truncated, _ = env.step(np.zeros(2, dtype=np.float32))
    assert np.isfinite(reward) and not terminated and not truncated


def test_a_failed_reset_during_a_flight_changes_nothing():
    env = gym.make(ENV)
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.zeros(2, dtype=np.float32))
    before, t_before = env.unwrapped.state, env.unwrapped.time_s
    with pytest.raises(ValueError, match="not flyable"):
        env.reset(options={"perturbation": {"altitude_ft": -20000.0}})
    np.testing.assert_array_equal(env.unwrapped.state, before)
    assert env.unwrapped.time_s == t_before
    assert not any(env.unwrapped._episode_perturbation.as_dict().values())
    _, reward, *_ = env.step(np.zeros(2, dtype=np.float32))
    assert np.isfinite(reward)


def test_a_failed_step_leaves_the_env_usable():
    env = gym.make(ENV)
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.step(np.array([np.nan, 0.0]))
    _, reward, *_ = env.step(np.zeros(2, dtype=np.float32))
    assert np.isfinite(reward)


# ------------------------------------------------------------------ numbers with their choices
def test_reproduce_claim_counts_only_cases_both_controllers_flew():
    """The quick subset flies II on two Table 1 cases: the claim says "of 2", never "5 of 2"."""
    from benchmarks.reproduction.flights import TABLE1_CONTROLLER_II, load_paper_numbers
    from benchmarks.reproduction.report import _claims, halving_check

    def flight(e_bar: float) -> dict:
        m = {"finished": True, "E_bar_ft": e_bar, "E_max_ft": 2 * e_bar}
        return {"metrics": {**m, "within_challenge_limits": True, "max_mach_error": 0.0}}

    paper = load_paper_numbers()
    idx: dict = {}
    for name in list(TABLE1_CONTROLLER_II)[:2]:
        idx[("comparison", name, "lu1")] = flight(50.0)
        idx[("comparison", name, "lu2")] = flight(40.0)
    for name in list(paper["table2"])[:2]:
        idx[("comparison", name, "lu1")] = flight(50.0)
        idx[("comparison", name, "lu3")] = flight(10.0)
    repro = SimpleNamespace(climb_ok=True, climb_error="", paper=paper, quick=True)
    claims = {c["claim"]: c for c in _claims(repro, idx, halving_check([]))}
    ii = claims["controller II better than controller I"]
    assert "in 2 of 2 Table 1 cases" in ii["ours"], ii["ours"]
    iii = claims["controller III better than I on most cases, usually better than II"]
    assert "below I's in 2 of 2 Table 2 cases" in iii["ours"], iii["ours"]
    assert "5 of" not in ii["ours"] + iii["ours"]


# ------------------------------------------------------------------ output sets
def test_output_set_is_all_old_or_all_new(tmp_path):
    from benchmarks.cli._output import check_output_dir, output_set

    out = tmp_path / "out"
    with output_set(out) as tmp:
        (tmp / "result.json").write_text("1")
        (tmp / "fig_a.png").write_text("a")
    with pytest.raises(RuntimeError), output_set(out) as tmp:  # a run that dies half way
        (tmp / "result.json").write_text("2")
        raise RuntimeError("killed")
    assert sorted(p.name for p in out.iterdir()) == ["fig_a.png", "result.json"]
    assert (out / "result.json").read_text() == "1"
    with output_set(out) as tmp:  # a complete new run replaces the set: no old figure stays
        (tmp / "result.json").write_text("3")
    assert sorted(p.name for p in out.iterdir()) == ["result.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    (tmp_path / ".out.tmp-999999999").mkdir()  # what a SIGKILLed run (pid gone) left
    check_output_dir(str(out), "--out", "result.json")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


# ------------------------------------------------------------------ help and output for people
def test_help_is_plain_text_with_defaults_and_a_version(capsys):
    from benchmarks.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    for name, p in sub.choices.items():
        text = p.format_help()
        assert "``" not in text and ":data:" not in text and ":class:" not in text, name
        for action in p._actions:
            if action.option_strings and action.dest != "help":
                assert action.help, f"{name} {action.option_strings[0]} has no help"
    fly_help = " ".join(sub.choices["fly"].format_help().split())
    assert "its randomisation) (default: 0)" in fly_help, fly_help
    code, out, _ = run(["--version"], capsys)
    assert code == 0 and out.startswith("lucontrol ")


def test_plain_output_is_rounded(capsys):
    code, out, _ = run(["trim", "--altitude-ft", "9800", "--mach", "0.5"], capsys)
    assert code == 0
    alpha = next(line for line in out.splitlines() if "alpha_deg" in line).split(":")[1].strip()
    assert len(alpha.replace("-", "").replace(".", "")) <= 4, alpha


def test_halving_requirement_leaves_out_controller_ii():
    """II's flights are reported, not required: the claim holds when I, III, III-QP and the open
    loop converge, whatever II does."""
    from benchmarks.reproduction.report import halving_check

    def result(section, policy, e_max, of=None):
        job = SimpleNamespace(section=section, case=SimpleNamespace(name="case"), policy=policy)
        m = {"finished": True, "crashed": False, "departed": False, "E_max_ft": e_max}
        return {"job": job, "of": of, "metrics": m}

    results = [
        result("comparison", "lu1", 100.0), result("halved", "lu1", 100.5, of="comparison"),
        result("comparison", "lu2", 100.0), result("halved", "lu2", 160.0, of="comparison"),
    ]  # fmt: skip
    h = halving_check(results)
    assert h["n_flights"] == 2 and h["n_within"] == 1 and not h["all_within"]
    assert h["n_required"] == 1 and h["required_within"]
    results[1] = result("halved", "lu1", 110.0, of="comparison")
    h = halving_check(results)
    assert not h["required_within"] and h["worst_required"]["policy"] == "lu1"
