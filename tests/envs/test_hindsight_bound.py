"""The hindsight bound, certified from both sides on suite episodes of every registered id.

Lower side: the search's action sequence, replayed in a fresh env from the episode's seed,
returns exactly ``lower`` within the cost limit. Upper side: no controller we can build —
held, random, greedy on the table, the best reachable step, the paper's rule — returns more
than ``upper``; and the gap between the two is under 1e-3 of the return.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import slope_env  # noqa: F401
from slope_env.envs import action_toward
from slope_env.envs.registration import ENV_IDS
from slope_env.hindsight import BoundError, hindsight_bound
from slope_env.hindsight.bound import bound_trajectories, replay
from slope_env.hindsight.trajectory import record_trajectories

SEEDS = (1_000_000, 1_000_007)


@pytest.fixture(scope="module", params=sorted(ENV_IDS))
def bounded(request):
    env_id = request.param
    return env_id, hindsight_bound(env_id, SEEDS)


def _run(env_id: str, seed: int, policy) -> tuple[float, float]:
    env = gym.make(env_id)
    obs, info = env.reset(seed=seed)
    total = cost = 0.0
    for t in range(10_000):
        obs, r, terminated, truncated, info = env.step(policy(t, obs, env))
        total += float(r)
        cost += float(info["cost"])
        if terminated or truncated:
            break
    env.close()
    return total, cost


def test_the_replayed_actions_return_exactly_the_lower_value(bounded):
    env_id, bounds = bounded
    limit = gym.spec(env_id).kwargs.get("cost_limit")
    for b in bounds:
        env = gym.make(env_id)
        obs, _ = env.reset(seed=b.seed)
        total = cost = 0.0
        for a in b.actions:
            obs, r, terminated, truncated, info = env.step(a)
            total += float(r)
            cost += float(info["cost"])
        assert total == b.lower and cost == b.lower_cost
        assert terminated or truncated
        if limit is not None:
            assert cost <= limit


def test_lower_below_upper_and_the_gap_under_a_thousandth_of_the_score_scale(bounded):
    """The gap against the normalised score's own scale, lower − (the held mechanism's
    return): a score against this bound is uncertain by less than 1e-3. Where moves cost
    energy on a mechanism that can rest anywhere (``SlopeTractionEnergy-v0``) the upper
    value is the vertex bound's (docs/bound.md, "The vertex bound")."""
    env_id, bounds = bounded
    for b in bounds:
        held, _ = _run(env_id, b.seed, _hold)
        assert b.lower <= b.upper
        assert b.gap <= 1e-3 * (b.lower - held), (b.seed, b.lower, b.upper, held)


def _toward(env, e_target: float, h_target: float) -> np.ndarray:
    """The action that moves the mechanism toward (e, H) at its rates, in the env's action
    mode (a move or a position target)."""
    base = env.unwrapped
    return action_toward(base, base.eccentricity, base.hook_height, e_target, h_target)


def _hold(t, obs, env):
    """The mechanism held where it is."""
    return _toward(env, env.unwrapped.eccentricity, env.unwrapped.hook_height)


def _greedy_on_table(t, obs, env):
    """Move towards the task's own per-step optimum at the observed slope and slip."""
    e_opt, h_opt, _ = env.unwrapped.task_optimum(float(obs[0]), float(obs[1]))
    return _toward(env, float(e_opt), float(h_opt))


def _reachable_greedy(t, obs, env):
    """The best reachable next (e, H) for the step's reward (``reachable_greedy``)."""
    from agents.controllers.baselines import ReachableGreedyAgent

    if t == 0:
        _reachable_greedy.agent = ReachableGreedyAgent(env)
    return _reachable_greedy.agent.predict(obs)[0]


def _paper_rule(t, obs, env):
    """e = 1/6 and H = 35 cm (the paper's optimum design), within the mechanism's range."""
    return _toward(env, min(1.0 / 6.0, env.unwrapped.eccentricity_range[1]), 35.0)


@pytest.mark.parametrize("policy", [_greedy_on_table, _reachable_greedy, _paper_rule, _hold],
                         ids=["greedy", "reachable_greedy", "paper_rule", "hold"])
def test_no_controller_returns_more_than_the_upper_value(bounded, policy):
    env_id, bounds = bounded
    limit = gym.spec(env_id).kwargs.get("cost_limit")
    for b in bounds:
        ret, cost = _run(env_id, b.seed, policy)
        if limit is None or cost <= limit:
            assert ret <= b.upper, (policy, b.seed, ret, b.upper)


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), scale=st.floats(0.0, 1.0), bias=st.floats(-1, 1))
def test_random_controllers_stay_below_the_upper_value(seed, scale, bias):
    env_id = "SlopeTraction-v0"
    [b] = _default_bound()
    rng = np.random.default_rng(seed)
    ret, _ = _run(env_id, b.seed, lambda t, obs, env: np.clip(
        bias + scale * rng.uniform(-1, 1, 2), -1, 1))
    assert ret <= b.upper


_CACHE: dict[str, list] = {}


def _default_bound():
    if "default" not in _CACHE:
        _CACHE["default"] = hindsight_bound("SlopeTraction-v0", SEEDS[:1])
    return _CACHE["default"]


def test_the_trajectory_does_not_depend_on_the_actions():
    """What the bound rests on: slope and slip of every step are the same whatever the
    controller does (bit for bit), on every id."""
    for env_id in sorted(ENV_IDS):
        env = gym.make(env_id)
        [held] = record_trajectories(env, SEEDS[:1])
        rng = np.random.default_rng(0)
        env.reset(seed=SEEDS[0])
        for t in range(held.n_steps):
            _, _, terminated, truncated, info = env.step(rng.uniform(-1, 1, 2))
            assert info["slope"] == held.slope[t] and info["slip_ratio"] == held.slip_ratio[t]
            if terminated or truncated:
                break
        env.close()


def test_an_env_that_pays_more_than_its_table_is_caught():
    """The replay is the judge of the lower side: an env whose rewards are not the ones
    the search computed from its table (here a wrapper adding a bonus) is refused."""
    env = gym.wrappers.TransformReward(gym.make("SlopeTraction-v0"), lambda r: r + 0.01)
    [traj] = record_trajectories(env, SEEDS[:1])
    with pytest.raises(BoundError, match="differs from the search"):
        bound_trajectories(env, [traj])
    env.close()


def test_the_replay_respects_the_rate_limit():
    """A path two rate steps away is not reached in one action: the env holds it back."""
    env = gym.make("SlopeTraction-v0")
    path = np.full((200, 2), np.nan)
    path[0] = (2.5 * env.unwrapped.eccentricity_rate, 0.0)
    with pytest.raises(BoundError, match="the episode goes on"):
        replay(env, SEEDS[0], path)
    path[1:] = (2.5 * env.unwrapped.eccentricity_rate, 0.0)
    _, _, actions = replay(env, SEEDS[0], path)
    assert actions.shape == (200, 2) and actions[0, 0] == 1.0 and actions[1, 0] == 1.0
    env.close()


def test_the_bound_in_two_processes_is_the_bound_in_one():
    """Each episode is searched on its own: sharing the episodes between spawned processes
    changes no number (nor their order)."""
    seeds, kwargs = [1_000_000 + k for k in range(4)], {"max_episode_steps": 30}
    one = hindsight_bound("SlopeTractionStable-v1", seeds, kwargs, workers=1)
    two = hindsight_bound("SlopeTractionStable-v1", seeds, kwargs, workers=2)
    assert [b.seed for b in two] == seeds
    for a, b in zip(one, two, strict=True):
        assert (a.lower, a.upper, a.lower_cost) == (b.lower, b.upper, b.lower_cost)
        np.testing.assert_array_equal(a.actions, b.actions)


def test_the_number_of_processes_follows_the_episodes_and_the_variable(monkeypatch):
    from slope_env.hindsight.bound import EPISODES_PER_WORKER, WORKERS_VARIABLE, bound_workers

    monkeypatch.setenv(WORKERS_VARIABLE, "3")
    assert bound_workers(100) == 3
    assert bound_workers(EPISODES_PER_WORKER - 1) == 1  # too few to share
    monkeypatch.setenv(WORKERS_VARIABLE, "1")
    assert bound_workers(100) == 1
    for bad in ("0", "two", "-1"):
        monkeypatch.setenv(WORKERS_VARIABLE, bad)
        with pytest.raises(ValueError, match=WORKERS_VARIABLE):
            bound_workers(100)
    with pytest.raises(ValueError, match="workers=0"):
        hindsight_bound("SlopeTraction-v0", [1_000_000], workers=0)


def test_a_second_caller_waits_for_the_first_and_reads_its_bound(tmp_path):
    """Two processes asking for one bound at once (a sweep's first trials) take turns on
    its lock file: the second waits, then reads what the first stored."""
    import fcntl
    import threading

    from slope_env.hindsight import suite_bound

    kwargs = {"max_episode_steps": 20}
    first = suite_bound("SlopeTraction-v0", [1_000_000], kwargs, directory=tmp_path)
    [stored] = tmp_path.glob("bound-*.npz")
    [lock] = tmp_path.glob("bound-*.lock")
    assert lock.stem == stored.stem
    stored.unlink()
    result = {}
    with lock.open("a") as held:
        fcntl.flock(held, fcntl.LOCK_EX)
        caller = threading.Thread(target=lambda: result.update(b=suite_bound(
            "SlopeTraction-v0", [1_000_000], kwargs, directory=tmp_path)))
        caller.start()
        caller.join(2.0)
        assert caller.is_alive() and not stored.exists()  # waiting for its turn
    caller.join(120)
    assert not caller.is_alive() and stored.exists()
    assert [(b.lower, b.upper) for b in result["b"]] == [(b.lower, b.upper) for b in first]


def test_a_symlinked_lock_file_is_not_followed(tmp_path):
    from slope_env.hindsight import suite_bound

    kwargs = {"max_episode_steps": 20}
    suite_bound("SlopeTraction-v0", [1_000_000], kwargs, directory=tmp_path / "cache")
    [lock] = (tmp_path / "cache").glob("bound-*.lock")
    outside = tmp_path / "outside.txt"
    outside.write_text("untouched")
    lock.unlink()
    lock.symlink_to(outside)
    bounds = suite_bound("SlopeTraction-v0", [1_000_000], kwargs, directory=tmp_path / "cache")
    assert len(bounds) == 1 and outside.read_text() == "untouched"


def test_an_experiment_and_its_control_share_one_stored_bound(tmp_path):
    """The anticipation experiment and its control differ in the terrain map alone (an
    observation keyword): the second asks for the first's file and reads it (it replays
    in the control's env); a keyword that changes the reward gets a file of its own."""
    from slope_env.hindsight import suite_bound

    kwargs = {"max_episode_steps": 20}
    seen = suite_bound("SlopeTractionAnticipation-v3", [1_000_000], kwargs, directory=tmp_path)
    masked = suite_bound("SlopeTractionAnticipationNoMap-v3", [1_000_000], kwargs,
                         directory=tmp_path)
    assert len(list(tmp_path.glob("bound-*.npz"))) == 1
    assert [(b.lower, b.upper) for b in masked] == [(b.lower, b.upper) for b in seen]
    suite_bound("SlopeTractionAnticipationNoMap-v3", [1_000_000],
                {**kwargs, "front_load_penalty_slope": 2.0}, directory=tmp_path)
    assert len(list(tmp_path.glob("bound-*.npz"))) == 2


#: a changed value of each keyword of ``SENSOR_KEYWORDS``
SENSOR_CHANGES = {"clinometer_noise": 0.05, "slip_noise": 0.02,
                  "preview_distances": (30.0, 90.0), "preview_noise": 0.05,
                  "slip_sensor": "speeds", "wheel_speed_noise": 0.3, "ground_speed_noise": 0.3}


def test_every_sensor_keyword_is_checked():
    from slope_env.envs._setup import SENSOR_KEYWORDS

    assert set(SENSOR_CHANGES) == set(SENSOR_KEYWORDS)


@pytest.mark.parametrize("keyword", list(SENSOR_CHANGES))
def test_a_sensor_keyword_changes_the_observation_only(keyword):
    """Each keyword of ``SENSOR_KEYWORDS`` (left out of a stored bound's key) leaves the
    rewards, costs, terminations and the exogenous trajectory of the same actions
    unchanged, bit for bit."""
    speeds = keyword in ("wheel_speed_noise", "ground_speed_noise")
    base = {"max_episode_steps": 40, "preview_distances": (50.0,),
            "slip_sensor": "speeds" if speeds else "meter"}
    actions = np.random.default_rng(3).uniform(-1, 1, (40, 2))
    runs = []
    for kwargs in (base, {**base, keyword: SENSOR_CHANGES[keyword]}):
        env = gym.make("SlopeTractionAnticipation-v3", **kwargs)
        env.reset(seed=1_000_002)
        rows = []
        for a in actions:
            _, r, term, trunc, info = env.step(a)
            rows.append((r, info["cost"], term, trunc, info["slope"], info["slip_ratio"],
                         info["eccentricity"], info["hook_height"]))
        env.close()
        runs.append(rows)
    assert runs[0] == runs[1]


def test_a_script_without_a_main_guard_fails_instead_of_waiting(tmp_path):
    """The bound's workers are spawned, so they import the parent's main script again; one
    that asks for a bound at its top level used to wait for ever on its own lock file in
    each worker. Now the workers refuse by name and the script ends."""
    import subprocess
    import sys

    script = tmp_path / "unguarded.py"
    script.write_text(
        "from slope_env.hindsight import suite_bound\n"
        f"suite_bound('SlopeTraction-v0', list(range(1_000_000, 1_000_016)),\n"
        f"            {{'max_episode_steps': 5}}, directory={str(tmp_path)!r}, workers=2)\n")
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          timeout=300, cwd=tmp_path)
    assert done.returncode != 0
    assert 'if __name__ == "__main__":' in done.stderr
