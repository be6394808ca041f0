"""The batched vector environment against N single environments, Gymnasium's vector API and SB3."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import lucontrol_env
from lucontrol_env.envs.vector_env import LuVectorEnv, make_vector_env
from lucontrol_env.model.airframe import TableFileError
from lucontrol_env.registration import VECTOR_ENTRY_POINTS
from lucontrol_env.sim.layout import FLIGHT
from lucontrol_env.sim.observation import OBS_DIM

#: Short episodes (truncation every 20 steps) and violent random actions (crashes, departures,
#: clipping), so every run crosses many autoreset boundaries.
SHORT = {"duration_s": 2.0, "control_dt_s": 0.1}
CASES = {
    "truncations": ("LuPointToPoint-v0", SHORT),
    "terminations": ("LuChallenge1-v0", {"control_dt_s": 0.5}),
    "randomised": ("LuChallenge1-v0", {"control_dt_s": 0.5, "randomisation": "paper"}),
    "climb": ("LuClimb-v0", {"control_dt_s": 0.5, "randomisation": "paper"}),
    "wind-profile": (
        "LuPointToPoint-v0",
        {
            **SHORT,
            "wind": [(0.0, 10.0), (9000.0, -25.0), (12000.0, 30.0)],
            "aero_scale": 0.8,
            "stabilator_rate_limit_deg_s": 24.0,
            "engine_lag_s": 0.5,
        },
    ),
}


def _single(env_id: str, kwargs: dict) -> gym.Env:
    return gym.make(env_id, **kwargs).unwrapped


def _actions(rng: np.random.Generator, steps: int, n: int) -> np.ndarray:
    return rng.uniform(-1.5, 1.5, size=(steps, n, 2)).astype(np.float32)


def _run_singles(envs, seed, actions):
    """N single envs driven as Gymnasium's next-step autoreset drives them."""
    obs = np.stack([e.reset(seed=seed + i)[0] for i, e in enumerate(envs)])
    out = [obs]
    done = [False] * len(envs)
    metrics = []
    for a in actions:
        step = []
        for i, e in enumerate(envs):
            if done[i]:
                o, _ = e.reset()
                r, te, tr, info = 0.0, False, False, {}
            else:
                o, r, te, tr, info = e.step(a[i])
            done[i] = te or tr
            if done[i]:
                metrics.append((i, info["episode_metrics"]))
            step.append((o, r, te, tr))
        out.append(tuple(np.array(v) for v in zip(*step, strict=True)))
    return out, metrics


def _run_vector(venv, seed, actions):
    out = [venv.reset(seed=seed)[0]]
    metrics = []
    for a in actions:
        o, r, te, tr, info = venv.step(a)
        out.append((o, r, te, tr))
        if "episode_metrics" in info:
            metrics.extend(sorted(venv.episode_summaries.items()))
    return out, metrics


def _bits(x):
    if isinstance(x, np.ndarray):
        return (x.dtype.str, x.shape, x.tobytes())
    return tuple(_bits(v) for v in x)


@pytest.mark.parametrize("case", sorted(CASES))
def test_bit_identical_to_single_envs(case):
    env_id, kwargs = CASES[case]
    if not _data_available(env_id):
        pytest.skip(f"{env_id}: reference data not built")
    n, steps, seed = 12, 120, 100
    actions = _actions(np.random.default_rng(7), steps, n)
    singles, single_metrics = _run_singles(
        [_single(env_id, kwargs) for _ in range(n)], seed, actions
    )
    venv = make_vector_env(n, env_id=env_id, n_threads=1, **kwargs)
    batched, batched_metrics = _run_vector(venv, seed, actions)
    assert len(single_metrics) >= n  # many episodes ended
    for k, (a, b) in enumerate(zip(singles, batched, strict=True)):
        assert _bits(a) == _bits(b), f"step {k} differs"
    assert single_metrics == batched_metrics


def test_bit_identical_on_the_parallel_path():
    env_id, kwargs = CASES["terminations"]
    n, steps, seed = 160, 40, 5
    actions = _actions(np.random.default_rng(3), steps, n)
    singles, _ = _run_singles([_single(env_id, kwargs) for _ in range(n)], seed, actions)
    venv = make_vector_env(n, env_id=env_id, **kwargs)
    assert venv.num_envs >= 128  # above PARALLEL_MIN_ENVS: the threaded kernel runs
    batched, _ = _run_vector(venv, seed, actions)
    assert _bits(singles) == _bits(batched)


def test_flat_integrator_is_the_integrator(airframe):
    """Inlining changes no number: the kernel's flat integrator against the same sources compiled
    function by function (fresh, so a stale cache of another module cannot interfere)."""
    from lucontrol_env.sim import kernel

    separate: dict = {}
    for name, (function, callees) in kernel.FLAT_PLAN.items():
        unused = [c for c in callees if c not in function.py_func.__code__.co_names]
        assert not unused, f"{name} no longer calls {unused}: update kernel._flat_integrator"
        separate[name] = kernel.recompiled(function, "never", **{c: separate[c] for c in callees})
    rng = np.random.default_rng(1)
    m = airframe.arrays
    profile = (np.array([0.0, 5000.0, 20000.0]), np.array([10.0, -20.0, 30.0]))
    work = np.empty((5, 6))
    for k in range(300):
        x = np.array([500.0, 0.05, 0.08, 0.0, 9800.0, 0.0]) + rng.normal(size=6) * [
            80.0, 0.05, 0.05, 0.1, 3000.0, 10.0,
        ]  # fmt: skip
        act = np.array([rng.uniform(-0.43, 0.26), rng.uniform(20.0, 135.0)])
        cmd = np.array([rng.uniform(-0.43, 0.26), rng.uniform(20.0, 135.0)])
        scale = rng.uniform(0.7, 1.3, size=3)
        args = (0.05, 5, k % 3, *profile, scale, 0.4 * (k % 2), 0.5 * (k % 4 == 1), work)
        x1, a1, x2, a2 = x.copy(), act.copy(), x.copy(), act.copy()
        separate["advance"](m, x1, a1, cmd, *args)
        kernel.advance(m, x2, a2, cmd, *args)
        assert x1.tobytes() == x2.tobytes() and a1.tobytes() == a2.tobytes(), (
            "the flat integrator differs; if a physics file changed since the kernel was cached, "
            "Numba's cache is stale (it only watches each function's own file): delete "
            "lucontrol_env/__pycache__/*.nb[ic]"
        )


def _ending_env(mode):
    """Four point-to-point envs; env 0 is truncated at step 20."""
    return make_vector_env(4, env_id="LuPointToPoint-v0", autoreset_mode=mode, n_threads=1, **SHORT)


def _hold(venv):
    return venv.core.flights[:, FLIGHT.previous_action].astype(
        np.float32
    )  # the previous (trim) actions


def test_next_step_autoreset():
    venv = _ending_env(AutoresetMode.NEXT_STEP)
    assert venv.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    first, _ = venv.reset(seed=0)
    hold = _hold(venv)
    for _ in range(19):
        _, _, te, tr, info = venv.step(hold)
        assert not (te | tr).any() and "episode_metrics" not in info
    final, reward, te, tr, info = venv.step(hold)
    assert tr.all() and not te.any()
    assert info["_episode_metrics"].all() and info["episode_metrics"]["finished"].all()
    assert list(info["termination_reason"]) == ["end of reference"] * 4
    assert not np.array_equal(final, first)
    # A bad action now raises before the pending resets change anything.
    before = venv.state
    with pytest.raises(ValueError, match="NaN"):
        venv.step(np.full((4, 2), np.nan))
    np.testing.assert_array_equal(venv.state, before)
    # The next step resets instead of stepping: the action is ignored, reward 0, not done.
    wild = np.full((4, 2), 1.0, dtype=np.float32)
    obs, reward, te, tr, info = venv.step(wild)
    np.testing.assert_array_equal(obs, first)
    np.testing.assert_array_equal(reward, np.zeros(4))
    assert not (te | tr).any()
    assert info["_perturbation"].all() and list(info["wind"]) == ["none"] * 4
    assert "episode_metrics" not in info
    obs2, *_ = venv.step(hold)
    assert not np.array_equal(obs2, first)


def test_same_step_autoreset():
    venv = _ending_env(AutoresetMode.SAME_STEP)
    first, _ = venv.reset(seed=0)
    hold = _hold(venv)
    for _ in range(19):
        venv.step(hold)
    obs, _, te, tr, info = venv.step(hold)
    assert tr.all()
    np.testing.assert_array_equal(obs, first)
    assert info["_final_obs"].all() and not np.array_equal(info["final_obs"], first)
    assert info["_final_info"].all() and info["final_info"]["episode_metrics"]["finished"].all()
    _, reward, te, tr, _ = venv.step(hold)
    assert not (te | tr).any() and np.all(reward > 0)


def test_disabled_autoreset_needs_a_masked_reset():
    venv = _ending_env(AutoresetMode.DISABLED)
    first, _ = venv.reset(seed=0)
    hold = _hold(venv)
    for _ in range(20):
        venv.step(hold)
    with pytest.raises(RuntimeError, match="reset_mask"):
        venv.step(hold)
    mask = np.array([True, True, False, False])
    obs, info = venv.reset(options={"reset_mask": mask})
    np.testing.assert_array_equal(info["_wind"], mask)
    np.testing.assert_array_equal(obs[:2], first[:2])
    venv.reset(options={"reset_mask": ~mask})
    venv.step(hold)


def test_seeding_and_reset_options():
    kwargs = {"control_dt_s": 0.5, "randomisation": "paper"}
    a = make_vector_env(6, env_id="LuChallenge1-v0", **kwargs)
    b = make_vector_env(6, env_id="LuChallenge1-v0", **kwargs)
    oa, ia = a.reset(seed=11)
    ob, ib = b.reset(seed=[11, 12, 13, 14, 15, 16])
    np.testing.assert_array_equal(oa, ob)
    np.testing.assert_array_equal(ia["aero_scale"], ib["aero_scale"])
    assert len(set(ia["perturbation"]["velocity_fps"])) == 6  # every env draws its own
    single = _single("LuChallenge1-v0", kwargs)
    o3, info3 = single.reset(seed=13)
    np.testing.assert_array_equal(oa[2], o3)
    assert ia["perturbation"]["alpha_deg"][2] == info3["perturbation"]["alpha_deg"]
    obs, info = a.reset(options={"perturbation": {"altitude_ft": 200.0}, "aero_scale": 1.3})
    np.testing.assert_array_equal(info["perturbation"]["altitude_ft"], np.full(6, 200.0))
    np.testing.assert_array_equal(info["aero_scale"], np.full((6, 3), 1.3))
    np.testing.assert_allclose(obs[:, 4] - obs[:, 10], 200.0 / 25000.0, atol=1e-6)


def test_bad_input_raises_and_changes_nothing():
    venv = make_vector_env(3, env_id="LuChallenge1-v0")
    with pytest.raises(RuntimeError):
        venv.step(np.zeros((3, 2)))
    venv.reset(seed=0)
    before = venv.state
    bad = np.zeros((3, 2))
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        venv.step(bad)
    with pytest.raises(ValueError, match="shape"):
        venv.step(np.zeros((2, 2)))
    np.testing.assert_array_equal(venv.state, before)
    with pytest.raises(ValueError, match="unknown reset options"):
        venv.reset(options={"gust": 1})
    with pytest.raises(ValueError, match="reset_mask"):
        venv.reset(options={"reset_mask": np.zeros(3, dtype=bool)})
    with pytest.raises(ValueError, match="not flyable"):
        venv.reset(options={"perturbation": {"altitude_ft": -12000.0}})
    for bad_n in (0, -1, 2.5, True):
        with pytest.raises(ValueError):
            make_vector_env(bad_n, env_id="LuChallenge1-v0")
    with pytest.raises(ValueError, match="autoreset_mode"):
        make_vector_env(2, env_id="LuChallenge1-v0", autoreset_mode="sometimes")
    with pytest.raises(ValueError, match="unknown env id"):
        make_vector_env(2, env_id="CartPole-v1")


def test_copies_and_pickles_fly_on_their_own_memory():
    import copy
    import gc
    import pickle

    venv = make_vector_env(3, env_id="LuChallenge1-v0", control_dt_s=0.5)
    venv.reset(seed=0)
    twin = copy.deepcopy(venv)
    clone = pickle.loads(pickle.dumps(venv))
    actions = np.random.default_rng(0).uniform(-1, 1, size=(3, 2))
    expected = venv.step(actions)[0]
    del venv
    gc.collect()
    for other in (twin, clone):
        np.testing.assert_array_equal(other.step(actions)[0], expected)
        assert other._table.table[0, 0] == other._table.get(0).ctypes.data


def test_step_info_carries_the_reward_terms():
    venv = make_vector_env(2, env_id="LuChallenge1-v0", step_info=True)
    single = _single("LuChallenge1-v0", {})
    venv.reset(seed=0)
    single.reset(seed=0)
    a = np.array([[0.1, 0.2], [0.1, 0.2]], dtype=np.float32)
    _, reward, _, _, info = venv.step(a)
    _, r1, _, _, info1 = single.step(a[0])
    assert reward[0] == r1
    for key in ("reward_altitude", "reward_pitch", "reward_velocity", "reward_smoothness"):
        assert info[key][0] == info1[key] and info[f"_{key}"].all()
    assert info["time_s"][0] == info1["time_s"]


def _data_available(env_id: str) -> bool:
    try:
        gym.make(env_id)
    except TableFileError:
        return False
    return True


def _registered_for_vector(env_id: str) -> bool:
    ep = gym.spec(env_id).vector_entry_point
    return ep == VECTOR_ENTRY_POINTS[env_id] or "task" in gym.spec(env_id).kwargs


@pytest.mark.parametrize("env_id", lucontrol_env.ENV_IDS)
def test_make_vec_for_every_id(env_id):
    if not _data_available(env_id):
        pytest.skip(f"{env_id}: reference data not built")
    assert _registered_for_vector(env_id)
    venv = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(venv, LuVectorEnv) and venv.num_envs == 3
    assert venv.spec is not None and venv.spec.id == env_id
    assert venv.observation_space.shape == (3, OBS_DIM)
    assert venv.action_space.shape == (3, 2)
    obs, _ = venv.reset(seed=0)
    assert obs.dtype == np.float32 and venv.observation_space.contains(obs)
    single = gym.make(env_id).unwrapped
    np.testing.assert_array_equal(obs[1], single.reset(seed=1)[0])
    venv.action_space.seed(0)
    obs, reward, te, tr, _ = venv.step(venv.action_space.sample())
    assert reward.shape == (3,) and reward.dtype == np.float64
    assert te.dtype == np.bool_ and tr.dtype == np.bool_ and np.isfinite(obs).all()


def test_memory_per_env_is_small_and_shared_data_is_not_per_env():
    small = make_vector_env(4, env_id="LuPointToPoint-v0", duration_s=10.0)
    big = make_vector_env(256, env_id="LuPointToPoint-v0", duration_s=600.0)
    per_env = big.memory_per_env_bytes()
    assert per_env <= 1024
    assert small.memory_per_env_bytes() == per_env  # independent of N and of the reference
    # Counted from the arrays themselves: everything with a leading axis of N.
    owners = [vars(big), vars(big._generators)]
    arrays = [
        v for o in owners for v in o.values() if isinstance(v, np.ndarray) and v.shape[:1] == (256,)
    ]
    assert sum(a.nbytes for a in arrays) / 256 == per_env


# ----------------------------------------------------------------------------- SB3 adapter
sb3 = pytest.importorskip("stable_baselines3")


def test_sb3_adapter_matches_dummy_vec_env():
    from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

    from lucontrol_env.envs.sb3_vec import make_sb3_vec_env

    n, steps = 5, 60
    env_id, kwargs = CASES["terminations"]
    ours = make_sb3_vec_env(env_id, n, seed=3, **kwargs)
    ref = DummyVecEnv([lambda: gym.make(env_id, **kwargs) for _ in range(n)])
    ref.seed(3)
    assert isinstance(ours, VecEnv)
    np.testing.assert_array_equal(ours.reset(), ref.reset())
    np.testing.assert_equal(ours.reset_infos[0], ref.reset_infos[0])  # aero_scale is an array
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(steps):
        a = rng.uniform(-1.5, 1.5, size=(n, 2)).astype(np.float32)
        o1, r1, d1, i1 = ours.step(a)
        o2, r2, d2, i2 = ref.step(a)
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)
        np.testing.assert_array_equal(d1, d2)
        assert o1.dtype == np.float32 and r1.dtype == np.float32 and d1.dtype == np.bool_
        assert isinstance(i1, list) and len(i1) == n
        for k in np.flatnonzero(d1):
            ended += 1
            np.testing.assert_array_equal(
                i1[k]["terminal_observation"], i2[k]["terminal_observation"]
            )
            assert i1[k]["TimeLimit.truncated"] == i2[k]["TimeLimit.truncated"]
            assert i1[k]["episode_metrics"] == i2[k]["episode_metrics"]
            assert i1[k]["episode"]["l"] > 0
    assert ended > 0


def test_sb3_adapter_api_and_ppo_learns():
    from stable_baselines3 import PPO
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from lucontrol_env.envs.sb3_vec import LuSB3VecEnv, make_sb3_vec_env

    env = make_sb3_vec_env("LuPointToPoint-v0", 4, seed=0, **SHORT)
    assert env.get_attr("max_episode_steps") == [20] * 4
    assert env.get_attr("control_dt_s", indices=[1]) == [0.1]
    assert env.env_is_wrapped(gym.Wrapper) == [False] * 4
    assert env.env_method("memory_per_env_bytes", indices=[0, 2])[0] <= 1024
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=512)
    assert len(model.ep_info_buffer) > 0  # the episode records reach SB3's logger
    assert all(e["l"] == 20 for e in model.ep_info_buffer)
    wrapped = VecNormalize(VecMonitor(env))
    PPO("MlpPolicy", wrapped, n_steps=32, batch_size=32, n_epochs=1, device="cpu").learn(128)
    mean, _ = evaluate_policy(model, env, n_eval_episodes=4)
    assert np.isfinite(mean)
    with pytest.raises(ValueError, match="SameStep"):
        LuSB3VecEnv(make_vector_env(2, env_id="LuChallenge1-v0"))


def test_float32_actions_fly_the_bits_of_their_float64_values():
    rng = np.random.default_rng(5)
    actions = _actions(rng, 60, 3)
    runs = []
    for dtype in (np.float32, np.float64):
        venv = make_vector_env(3, env_id="LuChallenge1-v0")
        single = _single("LuChallenge1-v0", {})
        out = [venv.reset(seed=2)[0]]
        single.reset(seed=2)
        for a in actions:
            out.append(venv.step(a.astype(dtype))[:2])
            if not single._done:
                obs, reward = single.step(a[0].astype(dtype))[:2]
                out.append((obs, np.array(reward)))
        runs.append(out)
    assert _bits(runs[0]) == _bits(runs[1])


def test_default_infos_hold_episode_ends_and_step_info_the_running_metrics():
    quiet = make_vector_env(2, env_id="LuChallenge1-v0", max_episode_steps=30)
    loud = make_vector_env(2, env_id="LuChallenge1-v0", max_episode_steps=30, step_info=True)
    quiet.reset(seed=0)
    loud.reset(seed=0)
    a = np.full((2, 2), 0.3)
    for k in range(30):
        _, r0, _, tr0, info0 = quiet.step(a)
        _, r1, _, tr1, info1 = loud.step(a)
        assert np.array_equal(r0, r1) and np.array_equal(tr0, tr1)
        if k < 29:
            assert info0 == {}
        for i in range(2):  # the compiled running metrics are the flight's metrics so far
            so_far = loud.episode_metrics(i)
            assert info1["E_max_ft"][i] == so_far["E_max_ft"]
            assert info1["E_bar_ft"][i] == so_far["E_bar_ft"]
            assert info1["crashed"][i] == so_far["crashed"]
            assert info1["time_s"][i] == pytest.approx((k + 1) * loud.control_dt_s, rel=1e-12)
    assert tr0.all() and set(info0) == {
        "episode_metrics",
        "_episode_metrics",
        "termination_reason",
        "_termination_reason",
    }
    assert info0["episode_metrics"]["E_bar_ft"].tolist() == info1["E_bar_ft"].tolist()
