"""Wrong input at every entry point gets a specific error that names the problem.

Entry points: env arguments and reset options, actions, task parameters, the ``lucontrol``
command line (exit code 2, one line on stderr, no traceback), policy specs and saved models. The
table and reference files and reference objects: ``tests/test_bad_files.py``.
"""

from __future__ import annotations

import importlib.util
import json
import tempfile
import zipfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from cli_run import run_lucontrol

import lucontrol_env
from lucontrol_env.model.provenance import model_stamp
from lucontrol_env.tasks import climb_data

REPO = Path(__file__).resolve().parents[1]
ENV = "LuChallenge1-v0"
NAN, INF = float("nan"), float("inf")


def make(env_id: str = ENV, **kwargs):
    return gym.make(env_id, **kwargs).unwrapped


# ------------------------------------------------------------------------------ env arguments
BAD_ENV_KWARGS = [
    ({"perturbation": {"speed": 3.0}}, r"unknown perturbation keys \['speed'\].*allowed"),
    ({"perturbation": {"velocity_fps": NAN}}, r"velocity_fps.*outside the allowed range"),
    ({"perturbation": {"velocity_fps": 401.0}}, r"velocity_fps=401.0 is outside.*400"),
    ({"perturbation": {"q_deg_s": -61.0}}, r"q_deg_s.*60"),
    ({"perturbation": {"alpha_deg": "x"}}, r"alpha_deg must be a number"),
    ({"perturbation": {"alpha_deg": "5"}}, r"alpha_deg must be a number; got '5'"),
    ({"perturbation": {"velocity_fps": True}}, r"velocity_fps must be a number; got True"),
    ({"perturbation": [1.0, 2.0]}, r"perturbation must be a dict"),
    ({"wind": "hurricane"}, r"unknown wind 'hurricane'.*allowed"),
    ({"wind": {"altitude_ft": [0, 1]}}, r"keys 'altitude_ft' and 'wind_fps'"),
    ({"wind": [(100.0, 1.0), (0.0, 2.0)]}, r"strictly ascending"),
    ({"wind": [(0.0, 1.0)]}, r"at least two altitudes"),
    ({"wind": [(0.0, 1e4), (1.0, 0.0)]}, r"500 ft/s"),
    ({"wind": [(0.0, NAN), (1.0, 0.0)]}, r"finite"),
    ({"wind": {"altitude_ft": [0, 1e4], "wind_fps": ["calm", "gusty"]}}, r"must be numbers"),
    ({"aero_scale": 5.0}, r"aero_scale.*\[0.3, 2.0\]"),
    ({"aero_scale": [1.0, 1.0, 1.0, 1.0]}, r"aero_scale must be one number or three"),
    ({"aero_scale": "big"}, r"aero_scale.*got 'big'"),
    ({"aero_scale": {"cl": 1.0}}, r"aero_scale.*got \{"),
    ({"aero_scale": 1j}, r"aero_scale"),
    ({"control_dt_s": 0.0}, r"control_dt_s must be a number of seconds in \[0.0001, 1\]"),
    ({"control_dt_s": -0.1}, r"control_dt_s"),
    ({"control_dt_s": 2.0}, r"control_dt_s"),
    ({"control_dt_s": NAN}, r"control_dt_s"),
    ({"control_dt_s": "fast"}, r"control_dt_s must be a number"),
    ({"control_dt_s": None}, r"control_dt_s must be a number"),
    ({"render_mode": "svg"}, r"render_mode must be None or 'rgb_array'"),
    ({"randomisation": "everything"}, r"unknown randomisation 'everything'"),
    ({"randomisation": 3}, r"randomisation must be None, 'paper'"),
    ({"randomisation": {"foo": 1}}, r"unknown randomisation fields \['foo'\]"),
    ({"randomisation": {"wind_probability": 2.0}}, r"wind_probability must be within \[0, 1\]"),
    ({"randomisation": {"wind_probability": "often"}}, r"wind_probability must be a number"),
    ({"randomisation": {"perturbation_ranges": {"speed": (0, 1)}}}, r"unknown randomisation keys"),
    ({"randomisation": {"perturbation_ranges": {"velocity_fps": (1.0,)}}}, r"velocity_fps.*pair"),
    ({"randomisation": {"perturbation_ranges": {"velocity_fps": "ab"}}}, r"velocity_fps.*pair"),
    ({"randomisation": {"perturbation_ranges": {"velocity_fps": (5, -5)}}}, r"low <= high"),
    ({"randomisation": {"perturbation_ranges": {"alpha_deg": (0, 90)}}}, r"alpha_deg.*45"),
    ({"randomisation": {"perturbation_ranges": [1]}}, r"perturbation_ranges must be a dict"),
    ({"randomisation": {"aero_scale_range": "x"}}, r"aero_scale_range must be a pair"),
    ({"randomisation": {"aero_scale_range": (2.0, 1.0)}}, r"aero_scale_range must satisfy"),
    ({"stabilator_rate_limit_deg_s": -1.0}, r"stabilator_rate_limit_deg_s must be a positive"),
    ({"engine_lag_s": "slow"}, r"engine_lag_s must be a positive"),
    ({"foo": 1}, r"unknown argument\(s\) \['foo'\] for LuChallenge1-v0; allowed: .*perturbation"),
    ({"airframe": 1.0}, r"airframe must be an Airframe"),
    ({"task": 4}, r"task must be one of \[1, 2, 3\]"),
    ({"task": True}, r"task must be one of"),
]


@pytest.mark.parametrize(("kwargs", "match"), BAD_ENV_KWARGS, ids=lambda v: repr(v)[:60])
def test_bad_env_argument_names_the_problem(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make(ENV, **kwargs)


@pytest.mark.parametrize("env_id", ["LuPointToPoint-v0", "LuChallenge3-v0"])
def test_unknown_argument_lists_the_allowed_ones_for_every_task(env_id):
    with pytest.raises(ValueError, match=r"unknown argument.*'speed'.*allowed: .*'wind'"):
        gym.make(env_id, speed=3.0)


def test_unflyable_initial_state_is_refused_at_reset_with_the_reason():
    env = make(perturbation={"altitude_ft": -20000.0})
    with pytest.raises(ValueError, match=r"not flyable \(crash: altitude below the ground"):
        env.reset(seed=0)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"gust": 1.0}, r"unknown reset options \['gust'\]; allowed"),
        ({"perturbation": {"q": 1.0}}, r"unknown perturbation keys \['q'\]"),
        ({"perturbation": {"theta_deg": 91.0}}, r"theta_deg.*90"),
        ({"wind": "storm"}, r"unknown wind 'storm'"),
        ({"aero_scale": 0.1}, r"aero_scale"),
    ],
)
def test_bad_reset_options_name_the_problem(options, match):
    env = make()
    with pytest.raises(ValueError, match=match):
        env.reset(seed=0, options=options)


def test_reset_options_that_are_not_a_dict():
    env = make()
    with pytest.raises(ValueError, match="options"):
        env.reset(seed=0, options=[("perturbation", {})])


# ------------------------------------------------------------------------------ actions
@pytest.mark.parametrize(
    ("action", "match"),
    [
        (np.array([NAN, 0.0]), r"NaN or infinity"),
        (np.array([0.0, INF], dtype=np.float32), r"NaN or infinity"),
        ([-INF, 0.0], r"NaN or infinity"),
        (np.zeros(3), r"shape \(2,\)"),
        (np.zeros((2, 2)), r"shape \(2,\)"),
        (0.5, r"shape \(2,\)"),
        (None, r"shape \(2,\)"),
        ([], r"shape \(2,\)"),
    ],
    ids=["nan", "inf-f32", "-inf-list", "shape3", "shape2x2", "scalar", "none", "empty"],
)
def test_bad_action_raises_and_changes_nothing(action, match):
    env = make()
    env.reset(seed=0)
    before, t_before = env.state, env.time_s
    with pytest.raises(ValueError, match=match):
        env.step(action)
    np.testing.assert_array_equal(env.state, before)
    assert env.time_s == t_before
    _, reward, *_ = env.step(np.zeros(2, dtype=np.float32))  # the episode goes on
    assert np.isfinite(reward)


@pytest.mark.parametrize(
    "action",
    [["a", "b"], "ab", np.array([{}, 0.0], dtype=object), np.array([1j, 0.0])],
    ids=["strings", "string", "object", "complex"],
)
def test_action_of_wrong_dtype_is_a_value_error_naming_the_action(action):
    env = make()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(action)


def test_step_before_reset_says_what_to_do():
    with pytest.raises(RuntimeError, match=r"call reset\(\)"):
        make().step(np.zeros(2, dtype=np.float32))


def test_out_of_range_actions_are_clipped_and_counted_not_refused():
    env = make()
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([1e300, -5.0]))
    assert info["clipped_actions"] == 2


# ------------------------------------------------------------------------------ task parameters
@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"duration_s": -5.0}, r"duration_s=-5.0 is outside the allowed range \[1, 1200\]"),
        ({"duration_s": 0.0}, r"duration_s"),
        ({"duration_s": INF}, r"duration_s"),
        ({"mach0": 5.0}, r"mach0=5.0 is outside the allowed range \[0.2, 2.5\]"),
        ({"machf": 0.0, "tau_v_s": 20.0}, r"machf"),
        ({"mach0": -1.0}, r"mach0"),
        ({"h0_ft": -100.0}, r"h0_ft=-100.0 is outside the allowed range \[0, 60000\]"),
        ({"hf_ft": -1.0}, r"hf_ft"),
        ({"hf_ft": 1e6}, r"hf_ft"),
        ({"tau_theta_s": 0.0}, r"tau_theta_s"),
        ({"tau_h_s": -1.0}, r"tau_h_s"),
        ({"tau_v_s": NAN}, r"tau_v_s"),
        ({"mach0": "fast"}, r"mach0 must be a number"),
        ({"h0_ft": None}, r"h0_ft must be a number"),
        ({"hf_ft": 12000.0, "tau_h_s": 0.0}, r"tau_h_s must be positive when hf_ft differs"),
        ({"machf": 0.8, "tau_v_s": 0.0}, r"tau_v_s must be positive when machf differs"),
        ({"h0_ft": 60000.0, "hf_ft": 60000.0, "mach0": 0.3, "machf": 0.3}, r"no trimmed level"),
    ],
    ids=lambda v: repr(v)[:50],
)
def test_physically_meaningless_task_parameters_name_the_parameter(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make("LuPointToPoint-v0", **kwargs)


# ------------------------------------------------------------------------------ policy specs
def _make_policy(spec, env_id=ENV):
    from baselines.registry import make_policy

    return make_policy(spec, env_id)


@pytest.fixture()
def user_modules(tmp_path, monkeypatch):
    (tmp_path / "lu_user_raises.py").write_text("raise RuntimeError('boom at import')\n")
    (tmp_path / "lu_user_syntax.py").write_text("def broken(:\n")
    (tmp_path / "lu_user_ok.py").write_text(
        "class NoPredict:\n    pass\n\ndef needs_args(x):\n    return x\n\npredict = 3\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    return tmp_path


@pytest.mark.parametrize(
    ("spec", "match"),
    [
        ("no-such-policy", r"unknown policy 'no-such-policy'; allowed: .*trim-hold"),
        ("no_such_module_xyz:thing", r"cannot import module 'no_such_module_xyz'"),
        ("lu_user_raises:thing", r"cannot import module 'lu_user_raises' \(RuntimeError: boom"),
        ("lu_user_syntax:thing", r"cannot import module 'lu_user_syntax' \(SyntaxError"),
        ("lu_user_ok:missing", r"module 'lu_user_ok' has no attribute 'missing'"),
        ("lu_user_ok:NoPredict", r"no predict\(observation, \.\.\.\) method"),
        ("lu_user_ok:needs_args", r"could not be built with no arguments \(TypeError"),
        ("lu_user_ok:predict", r"no predict"),
        (":thing", r"must look like module:object"),
        ("json:", r"must look like module:object"),
        ("", r"non-empty string"),
        (123, r"non-empty string"),
    ],
)
def test_policy_spec_that_does_not_resolve(user_modules, spec, match):
    with pytest.raises(ValueError, match=match):
        _make_policy(spec)


# ------------------------------------------------------------------------------ saved models
@pytest.fixture(scope="module")
def model_files(tmp_path_factory):
    """A real SB3 model, and broken variants of it."""
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO

    d = tmp_path_factory.mktemp("models")
    small = {"n_steps": 16, "batch_size": 16, "device": "cpu", "policy_kwargs": {"net_arch": [8]}}
    PPO("MlpPolicy", gym.make(ENV, control_dt_s=0.5), **small).save(d / "good.zip")
    # How it acts: trained at 0.5 s on absolute actions.
    meta = {"control_dt_s": 0.5, "action_transform": None, **model_stamp()}
    (d / "good.json").write_text(json.dumps(meta))
    PPO("MlpPolicy", "Pendulum-v1", **small).save(d / "pendulum.zip")
    raw = (d / "good.zip").read_bytes()
    (d / "truncated.zip").write_bytes(raw[: len(raw) // 2])
    (d / "empty.zip").write_bytes(b"")
    flipped = bytearray(raw)
    flipped[len(raw) // 3] ^= 0xFF
    (d / "flipped.zip").write_bytes(bytes(flipped))
    with zipfile.ZipFile(d / "not_sb3.zip", "w") as z:
        z.writestr("hello.txt", "not a model")
    with zipfile.ZipFile(d / "good.zip") as zin, zipfile.ZipFile(d / "old.zip", "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "_stable_baselines3_version":
                data = b"1.8.0"
            zout.writestr(item, data)
    return d


def test_saved_model_loads_and_predicts(model_files):
    policy = _make_policy(str(model_files / "good.zip"))
    obs, _ = gym.make(ENV).reset(seed=0)
    action, _ = policy.predict(obs)
    assert action.shape == (2,) and np.all(np.isfinite(action))


@pytest.mark.parametrize(
    ("name", "error", "match"),
    [
        ("missing.zip", FileNotFoundError, r"missing.zip not found"),
        ("truncated.zip", ValueError, r"not a zip archive \(truncated or corrupt\?\)"),
        ("empty.zip", ValueError, r"truncated or corrupt"),
        ("flipped.zip", ValueError, r"corrupt"),
        ("not_sb3.zip", ValueError, r"is not a .*Stable-Baselines3 model"),
        ("old.zip", ValueError, r"saved with Stable-Baselines3 1.8.0.*install"),
        ("pendulum.zip", ValueError, r"observations \(3,\) and actions \(1,\)"),
    ],
)
def test_broken_model_file_gets_a_specific_error(model_files, name, error, match):
    with pytest.raises(error, match=match):
        _make_policy(str(model_files / name))


# ------------------------------------------------------------------------------ command line
def _cli_cases(tmp: Path, model_dir: Path | None) -> dict[str, tuple[tuple[str, ...], str]]:
    """id -> (argv, a fragment the one-line message must contain)."""
    fly = ("fly", ENV, "--policy")
    blocker = tmp / "a_file"
    blocker.write_text("x")
    cases: dict[str, tuple[tuple[str, ...], str]] = {
        "no command": ((), "required: command"),
        "unknown command": (("nonsense",), "invalid choice"),
        "trim no args": (("trim",), "--altitude-ft"),
        "trim altitude text": (("trim", "--altitude-ft", "abc", "--mach", "0.5"), "invalid float"),
        "trim altitude nan": (("trim", "--altitude-ft", "nan", "--mach", "0.5"), "--altitude-ft"),
        "trim below ground": (("trim", "--altitude-ft", "-100", "--mach", "0.5"), "--altitude-ft"),
        "trim mach 5": (("trim", "--altitude-ft", "9800", "--mach", "5"), "--mach"),
        "envelope bogus flag": (("envelope", "--bogus"), "unrecognized arguments"),
        "fly unknown env": (("fly", "LuNothing-v0", "--policy", "random"), "unknown env"),
        "fly no policy": (("fly", ENV), "--policy"),
        "fly unknown policy": ((*fly, "no-such-policy"), "unknown policy"),
        "fly policy not importable": ((*fly, "no_such_module_xyz:thing"), "cannot import"),
        "fly policy factory fails": ((*fly, "json:loads"), "could not be built with no arguments"),
        "fly policy without predict": ((*fly, "os:path"), "no predict"),
        "fly policy empty module": ((*fly, ":thing"), "module:object"),
        "fly model missing": ((*fly, str(tmp / "missing.zip")), "not found"),
        "fly unknown perturbation": ((*fly, "random", "--perturb", "speed=3"), "speed"),
        "fly perturbation no value": ((*fly, "random", "--perturb", "velocity_fps"), "KEY=VALUE"),
        "fly perturbation text": ((*fly, "random", "--perturb", "velocity_fps=x"), "not a number"),
        "fly perturbation too big": ((*fly, "random", "--perturb", "q_deg_s=100"), "q_deg_s"),
        "fly unflyable start": (
            (*fly, "random", "--perturb", "altitude_ft=-20000"),
            "not flyable",
        ),
        "fly unknown wind": ((*fly, "random", "--wind", "storm"), "unknown wind"),
        "fly aero scale": ((*fly, "random", "--aero-scale", "9"), "aero_scale"),
        "fly aero scale text": ((*fly, "random", "--aero-scale", "big"), "invalid float"),
        "fly negative dt": ((*fly, "random", "--control-dt-s", "-1"), "--control-dt-s"),
        "fly tiny dt": ((*fly, "random", "--control-dt-s", "1e-9"), "--control-dt-s"),
        "fly nan dt": ((*fly, "random", "--control-dt-s", "nan"), "--control-dt-s"),
        "fly unknown env arg": ((*fly, "random", "--env-arg", "foo=1"), "unknown argument"),
        "fly env arg not a number": ((*fly, "random", "--env-arg", "task=two"), "not a number"),
        "fly task mach 5": (
            ("fly", "LuPointToPoint-v0", "--policy", "random", "--env-arg", "mach0=5"),
            "mach0",
        ),
        "fly task negative duration": (
            ("fly", "LuPointToPoint-v0", "--policy", "random", "--env-arg", "duration_s=-5"),
            "duration_s",
        ),
        "fly negative seed": ((*fly, "random", "--seed", "-1"), "--seed"),
        "fly seed text": ((*fly, "random", "--seed", "abc"), "invalid int"),
        "fly plot unwritable": (
            (*fly, "trim-hold", "--control-dt-s", "0.5", "--plot", str(blocker / "x.png")),
            "a_file",
        ),
        "fly env arg with its own option": (
            (*fly, "random", "--env-arg", "control_dt_s=0.1"),
            "set it with --control-dt-s",
        ),
        "fly perturbation given twice": (
            (*fly, "random", "--perturb", "q_deg_s=1", "--perturb", "q_deg_s=2"),
            "given twice",
        ),
        "bench unknown env": (("bench", "--env-id", "LuNothing-v0", "--quick"), "LuNothing"),
        "bench negative seconds": (("bench", "--seconds", "-1"), "--seconds"),
        "bench seconds text": (("bench", "--seconds", "abc"), "invalid float"),
        "reproduce zero workers": (("reproduce", "--workers", "0"), "--workers"),
        "trajopt unknown problem": (("trajopt", "--problem", "moon"), "invalid choice"),
        "train unknown algo": (("train", "--algo", "dqn", "--env", ENV), "invalid choice"),
        "train unknown env": (
            ("train", "--algo", "ppo", "--env", "LuNothing-v0", "--timesteps", "10"),
            "unknown env",
        ),
    }
    if model_dir is not None:
        cases["fly truncated model"] = ((*fly, str(model_dir / "truncated.zip")), "truncated")
        cases["fly model of another version"] = ((*fly, str(model_dir / "old.zip")), "1.8.0")
        cases["fly zip not a model"] = (
            (*fly, str(model_dir / "not_sb3.zip")),
            "Stable-Baselines3 model",
        )
    if not climb_data.CLIMB_FILE.exists():
        cases["fly climb without reference"] = (
            ("fly", "LuClimb-v0", "--policy", "random"),
            "lucontrol trajopt",
        )
    return cases


_HAS_SB3 = importlib.util.find_spec("stable_baselines3") is not None
#: Cases also run as a real subprocess (one or more per subcommand); all run in-process.
SUBPROCESS_CASES = (
    "no command",
    "unknown command",
    "trim mach 5",
    "fly unknown env",
    "fly policy factory fails",
    "fly unknown env arg",
    "fly negative seed",
    "fly truncated model",
    "fly plot unwritable",
    "bench negative seconds",
    "bench unknown env",
    "reproduce zero workers",
    "train unknown env",
    "fly climb without reference",
)


def _case_names() -> list[str]:
    with tempfile.TemporaryDirectory() as tmp:
        return list(_cli_cases(Path(tmp), Path(tmp) if _HAS_SB3 else None))


@pytest.fixture(scope="module")
def cli_cases(tmp_path_factory, request):
    model_dir = request.getfixturevalue("model_files") if _HAS_SB3 else None
    return _cli_cases(tmp_path_factory.mktemp("cli"), model_dir)


@pytest.fixture(scope="module")
def subprocess_results(cli_cases):
    """The subprocess cases, run a few at a time."""
    names = [n for n in SUBPROCESS_CASES if n in cli_cases]
    with ThreadPoolExecutor(max_workers=3) as pool:
        futures = {n: pool.submit(run_lucontrol, *cli_cases[n][0]) for n in names}
        return {n: f.result() for n, f in futures.items()}


def _check_one_line(returncode: int, stderr: str, fragment: str) -> None:
    lines = stderr.strip().splitlines()
    assert returncode == 2, (returncode, stderr[-2000:])
    assert "Traceback" not in stderr
    assert len(lines) == 1, stderr
    assert lines[0].startswith("lucontrol"), lines[0]
    assert fragment in lines[0], lines[0]


@pytest.mark.parametrize("case", _case_names())
def test_bad_command_line_exits_2_with_one_line(cli_cases, case, capsys, monkeypatch):
    """In-process: ``main`` returns 2 (or argparse exits 2) with one line and raises nothing."""
    from benchmarks.cli import main

    monkeypatch.delenv("LUCONTROL_DEBUG", raising=False)
    argv, fragment = cli_cases[case]
    capsys.readouterr()
    try:
        code = main(list(argv))
    except SystemExit as exc:
        code = exc.code
    _check_one_line(code, capsys.readouterr().err, fragment)


@pytest.mark.parametrize("case", [c for c in SUBPROCESS_CASES if c in _case_names()])
def test_bad_command_line_in_a_subprocess_no_traceback(subprocess_results, cli_cases, case):
    p = subprocess_results[case]
    _check_one_line(p.returncode, p.stderr, cli_cases[case][1])


def test_env_ids_of_the_cli_are_the_registered_ones():
    assert set(lucontrol_env.ENV_IDS) <= set(gym.registry)


def test_train_hyperparameter_that_is_not_yaml(capsys, monkeypatch):
    pytest.importorskip("stable_baselines3")
    from benchmarks.cli import main

    monkeypatch.delenv("LUCONTROL_DEBUG", raising=False)
    argv = ["train", "--algo", "ppo", "--env", ENV, "--timesteps", "10", "--hp", "learning_rate=["]
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    _check_one_line(code, capsys.readouterr().err, "--hp")
