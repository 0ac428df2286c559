"""The native vector env against N single envs, and the stable-baselines3 adapter."""

from __future__ import annotations

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import slope_env  # noqa: F401
from slope_env.envs import ENV_IDS, SlopeTractionVectorEnv
from slope_env.envs._core import INFO_KEYS

#: The documented float32 tolerance of the vector env against single envs (docs/envs.md,
#: "Vector env"): rtol 1e-6 plus an absolute tolerance by unit. Measured worst cases
#: (260 random steps, every id): T_D 2.6e-4 N, axle loads 1.2e-3 N, H_opt 5e-5 cm,
#: sinkages 2e-7 cm, slope and slip 6e-8, reward 4e-8. The energies of a task with a
#: mechanism drive [N·cm]: T_D's tolerance over the wheel travel s_0 = 7.07 cm.
RTOL = 1e-6
ATOL = {"N": 2e-3, "cm": 1e-4, "N·cm": 1.5e-2, "-": 1e-6}
UNIT = {"tractive_effort": "N", "T_D_opt": "N", "regret": "N", "front_load": "N",
        "rear_load": "N", "H_opt": "cm", "front_sinkage": "cm", "rear_sinkage": "cm",
        "hook_height": "cm", "H_opt_unconstrained": "cm", "T_D_opt_unconstrained": "N",
        "drawbar_work": "N·cm", "mechanism_energy": "N·cm"}
#: clinometer, slip meter (or wheel speed [cm/s]), e, H [cm]; then the ground speed [cm/s]
#: and the terrain previews [rad] where a task has them
OBS_ATOL = np.array([1e-6, 1e-5, 1e-6, 1e-4])
EXTRA_OBS_ATOL = 1e-5
REWARD_ATOL = 2e-7


def _assert_obs_close(a, b, where: str) -> None:
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    atol = np.concatenate([OBS_ATOL, np.full(a.shape[-1] - 4, EXTRA_OBS_ATOL)])
    bad = np.abs(a - b) > atol + RTOL * np.abs(b)
    assert not bad.any(), (where, a[bad], b[bad])


def _assert_info_equal(a: dict, b: dict, where: str) -> None:
    assert set(a) == set(b), (where, set(a) ^ set(b))
    for k in a:
        x, y = a[k], b[k]
        if isinstance(x, dict):
            _assert_info_equal(x, y, f"{where}/{k}")
        elif k.startswith("_") or np.asarray(x).dtype in (bool, object):
            if k == "final_obs":
                for u, v in zip(x, y, strict=True):
                    assert (u is None) == (v is None), where
                    if u is not None:
                        _assert_obs_close(u, v, where)
            else:
                np.testing.assert_array_equal(x, y, err_msg=f"{where}/{k}")
        else:
            np.testing.assert_allclose(x, y, rtol=RTOL, atol=ATOL[UNIT.get(k, "-")],
                                       err_msg=f"{where}/{k}")


def _compare(env_id: str, mode: AutoresetMode, steps: int, n: int = 5, seed: int = 21,
             **kwargs) -> dict:
    """Drive the native vector env and N single envs (SyncVectorEnv: copy k seeded with
    seed + k, Gymnasium's own autoreset) with the same actions; assert equal
    observations, rewards, terminations, truncations and info at every step."""
    vec = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                       autoreset_mode=mode, **kwargs)
    ref = gym.make_vec(env_id, num_envs=n, vectorization_mode="sync",
                       vector_kwargs={"autoreset_mode": mode}, **kwargs)
    assert isinstance(vec.unwrapped, SlopeTractionVectorEnv)
    ov, iv = vec.reset(seed=seed)
    orf, irf = ref.reset(seed=seed)
    _assert_obs_close(ov, orf, "reset")
    _assert_info_equal(iv, irf, "reset")
    rng = np.random.default_rng(5)
    counts = {"terminated": 0, "truncated": 0}
    for t in range(steps):
        a = rng.uniform(-1.3, 1.3, (n, 2)).astype(np.float32)
        rv, rr = vec.step(a), ref.step(a)
        _assert_obs_close(rv[0], rr[0], f"obs t={t}")
        np.testing.assert_allclose(rv[1], rr[1], rtol=RTOL, atol=REWARD_ATOL,
                                   err_msg=f"rew t={t}")
        np.testing.assert_array_equal(rv[2], rr[2], err_msg=f"terminated t={t}")
        np.testing.assert_array_equal(rv[3], rr[3], err_msg=f"truncated t={t}")
        _assert_info_equal(rv[4], rr[4], f"t={t}")
        counts["terminated"] += int(rv[2].sum())
        counts["truncated"] += int(rv[3].sum())
    vec.close()
    ref.close()
    return counts


@pytest.mark.parametrize("env_id", list(ENV_IDS))
def test_vector_env_equals_single_envs_for_every_id(env_id):
    counts = _compare(env_id, AutoresetMode.NEXT_STEP, steps=230, n=4, seed=3)
    assert counts["truncated"] == 4


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_vector_env_equals_single_envs_through_truncation(mode):
    counts = _compare("SlopeTraction-v0", mode, steps=215)
    assert counts["truncated"] == 5  # every copy crossed the 200-step limit


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_vector_env_equals_single_envs_through_terminations(mode):
    # leaving the wide variant's safety box terminates here, at copy-dependent times
    counts = _compare("SlopeTractionWide-v0", mode, steps=120, n=4,
                      terminate_on_safety_violation=True, slip_mode="steps",
                      initial_mechanism="random")
    assert counts["terminated"] >= 4


def test_vector_env_attributes_spaces_and_bad_actions():
    vec = gym.make_vec("SlopeTraction-v0", num_envs=3, vectorization_mode="vector_entry_point")
    u = vec.unwrapped
    assert u.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert u.max_episode_steps == 200
    assert u.single_observation_space == gym.make("SlopeTraction-v0").observation_space
    assert vec.observation_space.shape == (3, 4) and vec.action_space.shape == (3, 2)
    for name in ("eccentricity_rate", "hook_height_rate", "eccentricity_range",
                 "hook_height_range", "safety_eccentricity_range", "safety_hook_height_range"):
        assert getattr(u, name) == getattr(gym.make("SlopeTraction-v0").unwrapped, name)
    obs, info = vec.reset(seed=0)
    assert vec.observation_space.contains(obs)
    assert set(INFO_KEYS) <= set(info) and info["tractive_effort"].shape == (3,)
    for bad in (np.zeros((3, 3)), np.zeros((2, 2)), np.full((3, 2), np.nan),
                np.array([[0, 0], [0, np.inf], [0, 0]])):
        with pytest.raises(ValueError, match="actions"):
            vec.step(bad)
    big = vec.step(np.full((3, 2), 9.0))
    vec.reset(seed=0)
    one = vec.step(np.ones((3, 2)))
    np.testing.assert_array_equal(big[0], one[0])
    clone = pickle.loads(pickle.dumps(vec.unwrapped))
    a = np.full((3, 2), 0.25)
    np.testing.assert_array_equal(clone.step(a)[0], vec.step(a)[0])
    e_opt, h_opt, t_opt = u.table.optimum(info["slope"], info["slip_ratio"])
    assert e_opt.shape == (3,)


def test_vector_reset_options_apply_to_every_copy():
    vec = gym.make_vec("SlopeTraction-v0", num_envs=4, vectorization_mode="vector_entry_point")
    _, info = vec.reset(seed=0, options={"slope": 0.12, "slip_ratio": 0.3})
    for _ in range(10):
        _, _, _, _, info = vec.step(np.zeros((4, 2)))
    np.testing.assert_array_equal(info["slope"], 0.12)
    np.testing.assert_array_equal(info["slip_ratio"], 0.3)


def test_sb3_adapter_steps_and_reports_terminal_observations():
    from stable_baselines3.common.vec_env import VecMonitor

    from slope_env.envs.sb3 import make_sb3_vec_env

    venv = VecMonitor(make_sb3_vec_env("SlopeTraction-v0", num_envs=3, seed=4))
    obs = venv.reset()
    assert obs.shape == (3, 4) and obs.dtype == np.float32
    done_seen = False
    for t in range(201):
        obs, rew, dones, infos = venv.step(np.zeros((3, 2), np.float32))
        assert rew.shape == (3,) and len(infos) == 3
        assert set(INFO_KEYS) <= set(infos[0])
        if dones.any():
            done_seen = True
            assert t == 199
            for i in np.flatnonzero(dones):
                assert infos[i]["TimeLimit.truncated"]
                assert infos[i]["terminal_observation"].shape == (4,)
                assert "episode" in infos[i]  # VecMonitor saw the episode end
    assert done_seen
    venv.close()


def test_sb3_ppo_learns_a_few_steps():
    """PPO trains on the adapter's rollouts: the env's rewards reach its buffer and both
    the policy and the value head move."""
    import torch
    from stable_baselines3 import PPO

    from slope_env.envs.sb3 import make_sb3_vec_env

    venv = make_sb3_vec_env("SlopeTraction-v0", num_envs=4, seed=0, info_keys=())
    model = PPO("MlpPolicy", venv, n_steps=16, batch_size=32, n_epochs=2, seed=0,
                device="cpu")
    before = {k: v.clone() for k, v in model.policy.state_dict().items()}
    model.learn(64)
    assert model.num_timesteps == 64
    rewards = model.rollout_buffer.rewards  # the last rollout: T_D / W per step
    assert rewards.shape == (16, 4) and np.isfinite(rewards).all()
    assert np.ptp(rewards) > 0 and np.abs(rewards).max() < 1.0
    changed = {k for k, v in model.policy.state_dict().items() if not torch.equal(v, before[k])}
    assert any(k.startswith("action_net") for k in changed), changed
    assert any(k.startswith("value_net") for k in changed), changed
    action, _ = model.predict(venv.reset(), deterministic=True)
    assert action.shape == (4, 2) and np.all(np.abs(action) <= 1.0)


def test_vector_env_equals_single_envs_with_log_uniform_slip_steps():
    _compare("SlopeTraction-v0", AutoresetMode.NEXT_STEP, steps=80, n=3, slip_mode="log_steps",
             slip_range=(0.03, 0.45))


def _state_of(env) -> dict:
    """The env's episode state (everything but its configuration)."""
    return {k: copy.deepcopy(v) for k, v in vars(env).items()
            if k not in ("setup", "_interp", "_renderer")}


@pytest.mark.parametrize("vector", [True, False])
def test_a_random_soil_state_put_into_a_fresh_process_finds_its_soils(vector):
    """A state restored mid-episode (a checkpoint's) steps as the env it came from,
    though the fresh process's soil pool has built none of its soils' tables yet."""
    from slope_env.envs import table

    def make():
        if vector:
            return gym.make_vec("SlopeTractionRandomSoil-v0", num_envs=4,
                                vectorization_mode="vector_entry_point")
        return gym.make("SlopeTractionRandomSoil-v0").unwrapped

    a = make()
    a.reset(seed=11)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (6, 4, 2) if vector else (6, 2)).astype(np.float32)
    for act in actions[:3]:
        a.step(act)
    table.clear_memory("pool")  # as in a new process: no member's table built
    b = make()
    assert all(t is None for t in b.setup.pool.tables)
    vars(b).update(_state_of(a))
    for act in actions[3:]:
        got, want = b.step(act), a.step(act)
        np.testing.assert_array_equal(got[0], want[0])
        np.testing.assert_array_equal(got[1], want[1])
