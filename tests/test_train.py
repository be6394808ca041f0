"""Training: the configuration dataclass, the Zoo files, a tiny run that checkpoints and resumes."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

import lucontrol_env  # noqa: E402
from baselines.rl.config import ALGOS, HYPERPARAMS_DIR, TrainConfig, config_field_docs  # noqa: E402
from baselines.rl.zoo import read_entry, split_entry  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
TINY_PPO = {"n_steps": 64, "batch_size": 64, "n_epochs": 1}
TINY_SAC = {"learning_starts": 50, "buffer_size": 2000, "batch_size": 32}


def changed_keys(a: dict, b: dict) -> set[str]:
    """The keys whose values differ between two recipe entries (present in one only included)."""
    return {k for k in a.keys() | b.keys() if a.get(k) != b.get(k)}


def test_every_config_field_has_a_docstring():
    docs = config_field_docs()
    for f in dataclasses.fields(TrainConfig):
        assert docs.get(f.name), f"TrainConfig.{f.name} has no docstring"


@pytest.mark.parametrize(
    "bad",
    [
        {"algo": "dqn"},
        {"env_id": ""},
        {"total_timesteps": 0},
        {"control_dt_s": 2.0},
        {"vectorization": "fast"},
        {"run_name": "a/b"},
        {"n_envs": 0},
    ],
)
def test_config_rejects_bad_values(bad):
    with pytest.raises(ValueError):
        TrainConfig(**bad)


def test_run_names_follow_env_algo_seed_time():
    cfg = TrainConfig(algo="sac", env_id="LuClimb-v0", seed=3)
    assert cfg.default_run_name(now_s=1700000000) == "LuClimb-v0__sac__3__1700000000"
    mix = TrainConfig(env_id="LuChallenge1-v0,LuChallenge2-v0")
    assert mix.env_ids == ["LuChallenge1-v0", "LuChallenge2-v0"]


@pytest.mark.parametrize("algo", ALGOS)
def test_zoo_files_cover_every_env_with_the_learning_interval_and_randomisation(algo):
    data = yaml.safe_load((HYPERPARAMS_DIR / f"{algo}.yml").read_text())
    for env_id in lucontrol_env.ENV_IDS:
        entry = split_entry(read_entry(HYPERPARAMS_DIR / f"{algo}.yml", env_id))
        assert env_id in data
        assert entry.env_kwargs["control_dt_s"] == 0.1
        assert entry.env_kwargs["randomisation"] is not None
        assert entry.n_timesteps > 0 and entry.n_envs >= 1
        assert "policy" in entry.algo_kwargs
        assert entry.env_wrappers[0].endswith("IncrementalAction")


def test_wide_reward_file_differs_from_ppo_only_in_the_reward():
    wide = read_entry(HYPERPARAMS_DIR / "ppo_wide.yml", "LuClimb-v0")
    base = read_entry(HYPERPARAMS_DIR / "ppo.yml", "LuClimb-v0")
    assert wide.pop("env_wrapper") != base.pop("env_wrapper")
    assert wide == base


def test_calm_file_differs_from_ppo_only_in_the_optimiser():
    calm = read_entry(HYPERPARAMS_DIR / "ppo_calm.yml", "LuClimb-v0")
    base = read_entry(HYPERPARAMS_DIR / "ppo.yml", "LuClimb-v0")
    changed = changed_keys(base, calm)
    assert changed == {"n_envs", "batch_size", "learning_rate"}
    assert (calm["n_envs"], calm["batch_size"], calm["learning_rate"]) == (16, 512, 1e-4)


def test_six_round_file_differs_from_the_speed_recipe_only_in_the_rounds():
    six = read_entry(
        HYPERPARAMS_DIR / "ppo_point_to_point_warm_speed_rounds6.yml", "LuPointToPoint-v0"
    )
    base = read_entry(HYPERPARAMS_DIR / "ppo_point_to_point_warm_speed.yml", "LuPointToPoint-v0")
    six_warm, base_warm = six.pop("warm_start"), base.pop("warm_start")
    assert six == base
    assert (six_warm.pop("rounds"), base_warm.pop("rounds")) == (6, 3)
    assert six_warm == base_warm


def test_wide_policy_file_differs_from_the_six_round_recipe_only_in_the_policy_network():
    wide = read_entry(
        HYPERPARAMS_DIR / "ppo_point_to_point_warm_speed_rounds6_net256.yml", "LuPointToPoint-v0"
    )
    six = read_entry(
        HYPERPARAMS_DIR / "ppo_point_to_point_warm_speed_rounds6.yml", "LuPointToPoint-v0"
    )
    changed = changed_keys(wide, six)
    assert changed == {"policy_kwargs"}
    kwargs = split_entry(wide).algo_kwargs["policy_kwargs"]
    assert kwargs["net_arch"] == {"pi": [256, 256], "vf": [64, 64]}
    assert kwargs["log_std_init"] == -2.3


@pytest.mark.parametrize(
    ("recipe", "env_id"),
    [("sac_challenge_warm", f"LuChallenge{k}-v0") for k in (1, 2, 3)]
    + [("sac_point_to_point_warm", "LuPointToPoint-v0")],
)
def test_slow_sac_file_differs_from_its_recipe_only_in_the_learning_rate(recipe, env_id):
    slow = read_entry(HYPERPARAMS_DIR / f"{recipe}_slow.yml", env_id)
    base = read_entry(HYPERPARAMS_DIR / f"{recipe}.yml", env_id)
    changed = changed_keys(slow, base)
    assert changed == {"learning_rate"}
    assert (slow["learning_rate"], base["learning_rate"]) == (3e-5, 1e-4)


def test_six_round_sac_file_takes_the_slow_sac_recipe_with_the_six_round_ppo_clone():
    six_sac = read_entry(
        HYPERPARAMS_DIR / "sac_point_to_point_warm_speed_rounds6_slow.yml", "LuPointToPoint-v0"
    )
    slow = read_entry(HYPERPARAMS_DIR / "sac_point_to_point_warm_slow.yml", "LuPointToPoint-v0")
    six_ppo = read_entry(
        HYPERPARAMS_DIR / "ppo_point_to_point_warm_speed_rounds6.yml", "LuPointToPoint-v0"
    )
    changed = changed_keys(six_sac, slow)
    assert changed == {"warm_start"}
    sac_warm, slow_warm = dict(six_sac["warm_start"]), dict(slow["warm_start"])
    ppo_warm = six_ppo["warm_start"]
    assert sac_warm.pop("expert_kwargs") == ppo_warm["expert_kwargs"]
    assert sac_warm.pop("rounds") == ppo_warm["rounds"] == 6
    slow_warm.pop("rounds")
    assert sac_warm == slow_warm


def test_sac_challenge_entries_take_ppos_environment_side_and_expert_on_every_task():
    sac_path = HYPERPARAMS_DIR / "sac_challenge_warm.yml"
    ppo_path = HYPERPARAMS_DIR / "ppo_challenge_warm.yml"
    sac_task1 = read_entry(sac_path, "LuChallenge1-v0")
    for env_id in ("LuChallenge1-v0", "LuChallenge2-v0", "LuChallenge3-v0"):
        sac, ppo = read_entry(sac_path, env_id), read_entry(ppo_path, env_id)
        assert (sac["env_wrapper"], sac["env_kwargs"]) == (ppo["env_wrapper"], ppo["env_kwargs"])
        sac_warm, ppo_warm = dict(sac["warm_start"]), dict(ppo["warm_start"])
        assert (sac_warm.pop("anchor_batches"), sac_warm.pop("log_std")) == (2, -2.3)
        ppo_warm.pop("anchor_batches")
        assert sac_warm == ppo_warm
        same_sac_side = {k: v for k, v in sac.items() if k not in ("env_wrapper", "warm_start")}
        assert same_sac_side == {
            k: v for k, v in sac_task1.items() if k not in ("env_wrapper", "warm_start")
        }


def test_wide_reward_keeps_a_gradient_at_large_altitude_errors():
    from baselines.rl.wrappers import TrainingReward, TrainingRewardWide, tracking_reward

    obs = np.zeros((2, 40), dtype=np.float32)
    obs[:, 28] = np.array([2000.0, 3000.0]) / 500.0  # h errors of 2,000 and 3,000 ft
    narrow = tracking_reward(obs, TrainingReward.TERMS)
    wide = tracking_reward(obs, TrainingRewardWide.TERMS)
    assert wide[0] - wide[1] > 10 * (narrow[0] - narrow[1])
    assert tracking_reward(np.zeros(40, dtype=np.float32), TrainingRewardWide.TERMS) == (
        pytest.approx(1.0)
    )


def test_no_pitch_reward_is_the_env_reward_without_its_pitch_term():
    import gymnasium as gym

    from baselines.rl.wrappers import NoPitchReward, WideSpeedReward

    env = WideSpeedReward(NoPitchReward(gym.make("LuChallenge1-v0", control_dt_s=0.1)))
    env.reset(seed=0)
    wide = WideSpeedReward(gym.make("LuChallenge1-v0", control_dt_s=0.1))
    wide.reset(seed=0)
    for a in ([0.3, -0.2], [0.0, 0.4], [-0.5, 0.1]):
        obs, r, *_, info = env.step(np.array(a, dtype=np.float32))
        _, r_wide, *_, info_wide = wide.step(np.array(a, dtype=np.float32))
        assert info["reward_pitch"] > 0.5  # the term removed is not negligible
        assert r == pytest.approx(r_wide - 0.2 * info["reward_pitch"], abs=1e-5)
        assert info["env_reward"] == info_wide["env_reward"]  # the env's own, kept


def test_peak_altitude_reward_slope_grows_with_the_error_and_never_goes_negative():
    from baselines.rl.wrappers import peak_altitude_reward

    obs = np.zeros((5, 40), dtype=np.float32)
    obs[:, 28] = np.array([0.0, 100.0, 200.0, 500.0, 3000.0]) / 500.0  # h errors, ft
    term = peak_altitude_reward(obs)
    slope_100 = (peak_altitude_reward(obs[1:2] * 0.99) - term[1]) / 1.0  # per ft, at 100 ft
    slope_200 = (peak_altitude_reward(obs[2:3] * 0.995) - term[2]) / 1.0  # per ft, at 200 ft
    assert term[0] == pytest.approx(2.0)
    assert slope_200[0] == pytest.approx(2 * slope_100[0], rel=0.02)
    assert slope_100[0] * 100 == pytest.approx(0.16, rel=0.02)
    assert term[3] == 0.0 and term[4] == 0.0


def test_mach_first_reward_prices_speed_and_altitude_at_constant_rates_and_never_goes_negative():
    from baselines.rl.wrappers import MachFirstReward, hinge_reward

    obs = np.zeros((6, 40), dtype=np.float32)
    obs[:, 24] = np.array([0.0, 70.0, 200.0, 900.0, 2000.0, 0.0]) / 100.0  # V errors, ft/s
    obs[5, 28] = 30.0 / 500.0  # 30 ft of altitude error
    term = hinge_reward(obs, MachFirstReward.HINGES)
    assert term[0] == pytest.approx(8.0 + 4.4)
    # 130 ft/s of speed (200 -> 70 ft/s) outweighs the env's whole altitude term (0.6)
    assert term[1] - term[2] == pytest.approx(130 * 8.0 / 1200.0, rel=1e-4)
    assert term[1] - term[2] > 0.6
    assert (term[2] - term[3]) / 700 == pytest.approx((term[1] - term[2]) / 130, rel=1e-4)
    assert term[4] == pytest.approx(4.4)  # the speed term spent, never below 0
    # 1 ft/s of speed is worth about 15 ft of altitude: 30 ft cost what 2 ft/s cost
    assert term[0] - term[5] == pytest.approx(2 * 8.0 / 1200.0, rel=0.02)


def test_mach_first_ramp_phases_in_the_altitude_term_and_scales_the_crash_penalty():
    from baselines.rl.wrappers import (
        MachFirstRampReward,
        crash_scale,
        ramp_fraction,
        ramped_hinge_reward,
    )

    n0, n1 = MachFirstRampReward.RAMP_STEPS
    assert [ramp_fraction(n, (n0, n1)) for n in (0, n0, (n0 + n1) // 2, n1, 10 * n1)] == [
        0.0, 0.0, 0.5, 1.0, 1.0,
    ]  # fmt: skip
    obs = np.zeros((1, 40), dtype=np.float32)
    obs[0, 28] = 5000.0 / 500.0  # 5,000 ft below or above the reference, on speed
    hinges = MachFirstRampReward.HINGES
    assert ramped_hinge_reward(obs, hinges, 0.0)[0] == pytest.approx(8.0)  # the dive is free
    assert ramped_hinge_reward(obs, hinges, 1.0)[0] == pytest.approx(8.0 + 13.2 * (5 / 6))
    assert crash_scale(hinges) == pytest.approx(8.0 + 13.2)


def test_max_error_reward_charges_an_episode_its_largest_errors_once():
    import gymnasium as gym

    from baselines.rl.wrappers import MaxErrorReward, max_error_increment

    w_h, w_v = MaxErrorReward.WEIGHTS
    tol = MaxErrorReward.SPEED_TOLERANCE_FPS
    # the increments of the running maxima, never for an error below them
    pen, peak = max_error_increment(np.array([50.0, 0.0]), np.array([80.0, 5.0]), (w_h, w_v))
    assert pen == pytest.approx(30 * w_h + 5 * w_v) and list(peak) == [80.0, 5.0]
    pen, peak = max_error_increment(peak, np.array([10.0, 1.0]), (w_h, w_v))
    assert pen == 0.0 and list(peak) == [80.0, 5.0]
    # over an episode flown at trim (task 1's 200 ft step never closed, speed held), the penalty
    # sums to W_h E_max; a second episode starts its maxima again
    env = MaxErrorReward(gym.make("LuChallenge1-v0", control_dt_s=0.1))
    for seed in (0, 1):
        env.reset(seed=seed)
        shaped, worst_v = 0.0, 0.0
        while True:
            obs, r, terminated, truncated, info = env.step(np.zeros(2, dtype=np.float32))
            shaped += r - info["env_reward"]
            worst_v = max(worst_v, abs(float(obs[24]) * 100.0))
            if terminated or truncated:
                break
        e_max = info["episode_metrics"]["E_max_ft"]
        assert e_max > 150.0
        assert -shaped == pytest.approx(w_h * e_max + w_v * max(0.0, worst_v - tol), rel=1e-4)


def test_mach_first_ramp_charges_a_crash_its_scaled_penalty():
    import gymnasium as gym

    from baselines.rl.wrappers import MachFirstRampReward, ramped_hinge_reward

    env = MachFirstRampReward(
        gym.make("LuChallenge1-v0", control_dt_s=0.1, ground_altitude_ft=9700.0)
    )
    env.reset(seed=0)
    for _ in range(200):  # full nose-down stabilator, idle: into the raised ground
        obs, r, terminated, truncated, info = env.step(np.array([1.0, -1.0], dtype=np.float32))
        extra = r - info["env_reward"] - ramped_hinge_reward(obs, env.HINGES, 0.0)
        if terminated:
            break
        assert extra == pytest.approx(0.0, abs=1e-6)
    assert terminated and info["crashed"]
    assert extra == pytest.approx(21.2 * -50.0)


def test_batched_ramp_reward_matches_the_per_env_one_through_its_ramp(monkeypatch, tmp_path):
    from baselines.rl import vec_wrappers, wrappers

    for cls in (wrappers.MachFirstRampReward, vec_wrappers.VecMachFirstRampReward):
        monkeypatch.setattr(cls, "RAMP_STEPS", (100, 400))  # the ramp inside the 700 steps
    entry = yaml.safe_load((HYPERPARAMS_DIR / "ppo_challenge.yml").read_text())["LuChallenge1-v0"]
    entry["env_wrapper"] = [
        f"baselines.rl.wrappers.{name}"
        for name in ("IncrementalAction", "MachFirstRampReward", "EpisodeMetricsInfo")
    ]
    path = tmp_path / "ramp.yml"
    path.write_text(yaml.safe_dump({"LuChallenge1-v0": entry}))
    _assert_batched_stack_matches(str(path), "LuChallenge1-v0")


def test_climb_randomisation_keeps_the_aircraft_above_ground():
    from lucontrol_env.tasks.scenarios import parse_randomisation

    for algo in ALGOS:
        entry = split_entry(read_entry(HYPERPARAMS_DIR / f"{algo}.yml", "LuClimb-v0"))
        spec = parse_randomisation(entry.env_kwargs["randomisation"])
        assert spec.perturbation_ranges["altitude_ft"][0] >= 0.0
        assert spec.aero_scale_range == (0.7, 1.3) and spec.wind_probability == 0.5


def test_incremental_action_map_holds_trim_at_zero():
    from baselines.rl.wrappers import incremental_to_env_action

    obs = np.zeros((3, 40), dtype=np.float32)
    obs[:, 36:38] = [[0.5, -0.2], [0.95, -0.95], [0.0, 0.0]]
    a = np.array([[0.0, 0.0], [1.0, -1.0], [5.0, -5.0]], dtype=np.float32)
    out = incremental_to_env_action(obs, a, gain=0.2)
    np.testing.assert_allclose(out, [[0.5, -0.2], [1.0, -1.0], [0.2, -0.2]], atol=1e-6)


def _tiny(tmp_path: Path, algo: str, steps: int, resume: bool = False) -> TrainConfig:
    return TrainConfig(
        algo=algo,
        env_id="LuChallenge1-v0",
        total_timesteps=steps,
        seed=0,
        out_dir=str(tmp_path),
        run_name=f"tiny_{algo}",
        resume=resume,
        n_envs=2,
        checkpoint_freq=128,
        eval_freq=128,
        n_eval_episodes=1,
        progress_bar=False,
        tensorboard=True,
        extra_hyperparams=TINY_PPO if algo == "ppo" else TINY_SAC,
    )


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_tiny_run_writes_checkpoints_and_resumes(tmp_path, algo):
    from baselines.rl.callbacks import latest_checkpoint
    from baselines.rl.train import train

    first = train(_tiny(tmp_path, algo, 256))
    run = first.run_dir
    ckpt = latest_checkpoint(run / "checkpoints")
    assert ckpt is not None and ckpt["timesteps"] == first.timesteps >= 256
    assert (run / "model.zip").is_file() and (run / "model_vecnormalize.pkl").is_file()
    assert any((run / "tb").rglob("events.out.tfevents*"))
    assert (run / "eval" / "evaluations.npz").is_file()
    if algo == "sac":
        assert "replay_buffer" in ckpt
    with pytest.raises(ValueError, match="--resume"):
        train(_tiny(tmp_path, algo, 256))

    second = train(_tiny(tmp_path, algo, 512, resume=True))
    assert second.run_dir == run
    assert second.timesteps >= 512
    assert second.wall_time_s >= first.wall_time_s
    # the paper's metrics of every evaluation episode, at the evaluations' steps, resumed too
    with (
        np.load(run / "eval" / "evaluations.npz") as ev,
        np.load(run / "eval" / "metrics.npz") as m,
    ):
        assert m["timesteps"].tolist() == ev["timesteps"].tolist()
        assert m["E_max_ft"].shape == ev["results"].shape
        assert np.all(np.isfinite(m["E_max_ft"])) and np.all(m["E_max_ft"] >= m["E_bar_ft"])
        assert np.all(m["max_mach_error"] >= 0.0)
    meta = json.loads((run / "model.json").read_text())
    assert meta["timesteps"] == second.timesteps and meta["seed"] == 0
    assert meta["command"].startswith(f"lucontrol train --algo {algo} --env LuChallenge1-v0")
    assert meta["control_dt_s"] == 0.1
    assert meta["action_transform"]["kind"] == "incremental"
    assert meta["library_versions"]["stable-baselines3"]


def test_resume_without_a_run_is_a_clear_error(tmp_path):
    from baselines.rl.train import train

    with pytest.raises(FileNotFoundError, match="nothing to resume"):
        train(_tiny(tmp_path, "ppo", 256, resume=True))


def test_cli_train_bad_env_exits_2(capsys):
    from benchmarks.cli import main

    assert main(["train", "--algo", "ppo", "--env", "NoSuchEnv-v0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown env" in err[0]


@pytest.mark.slow
def test_rl_zoo_trains_with_our_hyperparameters(tmp_path):
    cmd = [
        sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "LuChallenge1-v0",
        "--gym-packages", "lucontrol_env", "--conf-file",
        str(HYPERPARAMS_DIR / "ppo.yml"), "-n", "256", "--eval-freq", "-1", "-f", str(tmp_path),
        "--hyperparams", "n_steps:64", "batch_size:64", "n_epochs:1", "n_envs:2",
    ]  # fmt: skip
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert list(tmp_path.rglob("LuChallenge1-v0.zip"))
    assert list(tmp_path.rglob("vecnormalize.pkl"))


@pytest.mark.parametrize(
    ("conf", "env_id"),
    [("ppo.yml", "LuChallenge1-v0"), ("ppo_challenge.yml", "LuChallenge2-v0")],
)
def test_batched_wrappers_match_the_per_env_wrappers(conf, env_id):
    _assert_batched_stack_matches(str(HYPERPARAMS_DIR / conf), env_id)


@pytest.mark.parametrize("path", sorted(HYPERPARAMS_DIR.glob("*.yml")), ids=lambda p: p.name)
def test_every_hyperparameter_file_makes_its_envs_and_wrappers(path):
    """Each entry of each shipped Zoo file builds its env (its randomisation drawn at a reset)
    and names wrappers that import."""
    import gymnasium as gym

    from baselines.rl.train import resolve_object

    for env_id in yaml.safe_load(path.read_text()):
        entry = split_entry(read_entry(path, env_id))
        env = gym.make(env_id, **entry.env_kwargs)
        obs, _ = env.reset(seed=0)
        assert np.all(np.isfinite(obs))
        for name in entry.env_wrappers:
            env = resolve_object(name)(env)
        env.close()


def test_batched_reward_studies_match_the_per_env_wrappers(tmp_path):
    entry = yaml.safe_load((HYPERPARAMS_DIR / "ppo_challenge.yml").read_text())["LuChallenge1-v0"]
    entry["env_wrapper"] = [
        f"baselines.rl.wrappers.{name}"
        for name in ("IncrementalAction", "NoPitchReward", "WideSpeedReward",
                     "PeakAltitudeReward", "MachFirstReward", "MaxErrorReward",
                     "EpisodeMetricsInfo")
    ]  # fmt: skip
    path = tmp_path / "studies.yml"
    path.write_text(yaml.safe_dump({"LuChallenge1-v0": entry}))
    _assert_batched_stack_matches(str(path), "LuChallenge1-v0")


def _assert_batched_stack_matches(hyperparams_file, env_id):
    from baselines.rl.config import TrainConfig
    from baselines.rl.train import load_entry, make_vec_env

    cfg = TrainConfig(algo="ppo", env_id=env_id, n_envs=3, hyperparams_file=hyperparams_file)
    entry = load_entry(cfg)
    entry.env_kwargs = {"control_dt_s": 0.1}  # no randomisation: both stacks fly the same cases
    native = make_vec_env(cfg, entry, 3, 0, None, "native")
    dummy = make_vec_env(cfg, entry, 3, 0, None, "dummy")
    assert "VecMonitor" in type(native).__name__
    np.testing.assert_allclose(native.reset(), dummy.reset(), atol=1e-6)
    rng = np.random.default_rng(0)
    for _ in range(700):  # past the 600-step episode end and its reset
        a = rng.uniform(-1, 1, size=(3, 2)).astype(np.float32)
        o1, r1, d1, _ = native.step(a)
        o2, r2, d2, _ = dummy.step(a)
        np.testing.assert_allclose(o1, o2, atol=1e-4)
        np.testing.assert_allclose(r1, r2, atol=1e-4)
        np.testing.assert_array_equal(d1, d2)
