"""A mechanism on detents (``mechanism_detents``): where it can rest, what its keywords
refuse, and the hindsight search that is exact on it (every position is a node).
"""

from __future__ import annotations

import itertools
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import slope_env  # noqa: F401
from slope_env.envs.registration import ENV_IDS
from slope_env.envs.slope_traction import SlopeTractionEnv
from slope_env.envs.vector import SlopeTractionVectorEnv
from slope_env.hindsight import hindsight_bound
from slope_env.hindsight.bound import lattice_for, setup_of
from slope_env.hindsight.dp import ROUNDING_MARGIN, Episodes, lower, rules_at
from slope_env.hindsight.lattice import Lattice

ENERGY = "SlopeTractionEnergy-v1"
KW = ENV_IDS[ENERGY]


def _on(x: np.ndarray, nodes: np.ndarray) -> bool:
    return bool(np.isin(np.asarray(x, dtype=np.float64), nodes).all())


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_the_mechanism_rests_only_on_the_search_lattice_nodes(seed):
    """Bit for bit: the single and the vector env place (e, H) on the detent lattice's
    nodes, whatever the actions, and agree with each other."""
    single = SlopeTractionEnv(**KW)
    vec = SlopeTractionVectorEnv(num_envs=2, **KW)
    lat = lattice_for(setup_of(single))
    rng = np.random.default_rng(seed)
    _, info = single.reset(seed=seed)
    _, vinfo = vec.reset(seed=[seed, seed + 1])
    assert _on([info["eccentricity"]], lat.eccentricity)
    for _ in range(25):
        a = rng.uniform(-1.0, 1.0, 2).astype(np.float32)
        _, _, _, _, info = single.step(a)
        _, _, _, _, vinfo = vec.step(np.stack([a, -a]))
        assert _on([info["eccentricity"]], lat.eccentricity)
        assert _on([info["hook_height"]], lat.hook_height)
        assert _on(vinfo["eccentricity"], lat.eccentricity)
        assert _on(vinfo["hook_height"], lat.hook_height)
        assert vinfo["eccentricity"][0] == info["eccentricity"]
        assert vinfo["hook_height"][0] == info["hook_height"]
    single.close()
    vec.close()


def test_a_command_under_half_a_detent_leaves_the_mechanism_still_and_costs_nothing():
    env = SlopeTractionEnv(**KW)
    _, info = env.reset(seed=4)
    e0, h0 = info["eccentricity"], info["hook_height"]
    pe, ph = KW["mechanism_detents"]
    small = np.array([0.49 * pe / env.eccentricity_rate, 0.49 * ph / env.hook_height_rate],
                     dtype=np.float32)
    _, _, _, _, info = env.step(small)
    assert (info["eccentricity"], info["hook_height"]) == (e0, h0)
    assert info["mechanism_energy"] == 0.0
    _, _, _, _, info = env.step(np.ones(2, dtype=np.float32))  # a full step: 2 and 7 detents
    assert info["eccentricity"] == pytest.approx(e0 + 2 * pe, abs=1e-15)
    assert info["hook_height"] == pytest.approx(h0 + 7 * ph, abs=1e-12)
    assert info["mechanism_energy"] > 0.0


@pytest.mark.parametrize("kwargs,match", [
    ({"mechanism_detents": (1.0 / 100.0, 0.5)}, "not a whole number of pitches"),
    ({"mechanism_detents": (1.0 / 120.0, 0.3)}, "not a whole number of pitches"),
    ({"mechanism_detents": (0.0, 0.5)}, "finite number > 0"),
    ({"mechanism_detents": (float("nan"), 0.5)}, "finite number > 0"),
    ({"mechanism_detents": 0.5}, r"\(Δe, ΔH\) pair"),
    ({"mechanism_detents": (1.0, 2.0, 3.0)}, r"\(Δe, ΔH\) pair"),
])
def test_bad_detents_are_refused_naming_what_is_wrong(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SlopeTractionEnv(**dict(ENV_IDS["SlopeTractionStable-v1"], **kwargs))


def test_detents_are_refused_where_the_mechanism_can_leave_the_safety_box():
    with pytest.raises(ValueError, match="cannot leave the safety box"):
        gym.make("SlopeTractionWide-v1", mechanism_detents=(1.0 / 120.0, 0.5))


def test_the_bound_is_exact_on_detents_and_a_path_above_it_is_impossible():
    """Upper − lower is the rounding margin alone; no controller we run passes the upper
    value (the greedy chase, its opposite, random commands)."""
    seeds = (1_000_000, 1_000_005)
    bounds = hindsight_bound(ENERGY, seeds, env_kwargs={"max_episode_steps": 40})
    rng = np.random.default_rng(0)
    for b in bounds:
        assert 0.0 <= b.gap <= 40 * ROUNDING_MARGIN + 1e-12
        env = gym.make(ENERGY, max_episode_steps=40)
        for trial in range(6):
            obs, _ = env.reset(seed=b.seed)
            total, done = 0.0, False
            while not done:
                if trial == 0:  # towards the task's per-step optimum
                    e, h, _ = env.unwrapped.task_optimum(float(obs[0]), float(obs[1]))
                    a = np.array([(e - obs[2]) / env.unwrapped.eccentricity_rate,
                                  (h - obs[3]) / env.unwrapped.hook_height_rate])
                else:
                    a = rng.uniform(-1, 1, 2)
                obs, r, term, trunc, _ = env.step(np.clip(a, -1, 1).astype(np.float32))
                total += float(r)
                done = term or trunc
            assert total <= b.upper
        env.close()


def test_a_per_rate_other_than_the_detents_is_refused():
    env = gym.make(ENERGY)
    with pytest.raises(ValueError, match="the detents"):
        lattice_for(setup_of(env), (4, 7))
    env.close()


# ---- the search at the feasibility edge: a planted problem, every path enumerated ------
def _planted_edge():
    """3 x 3 nodes, 3 steps; node (1, 1) of step 1 sits exactly on the feasibility edge
    (the table's 0.5), with a large T_D were the vehicle to run there."""
    e, h = np.array([0.0, 0.1, 0.2]), np.array([0.0, 1.0, 2.0])
    lattice = Lattice(e, h, (1, 1), (1, 1), (np.zeros(3, np.intp), np.zeros(3, np.intp)),
                      (np.zeros(3), np.zeros(3)))
    setup = SimpleNamespace(
        weight=10.0, front_load_fraction=None, cost_limit=None, safety_penalty=0.0,
        infeasible_reward=-1.0, terminate_on_infeasible=False, can_leave_box=False,
        eccentricity_rate=0.1, hook_height_rate=1.0, eccentricity_range=(0.0, 0.2),
        hook_height_range=(0.0, 2.0), safety_eccentricity_range=(0.0, 0.2),
        safety_hook_height_range=(0.0, 2.0), mechanism_drive=None,
        safety_penalty_slope=None, front_load_penalty_slope=None,
        terminate_on_safety_violation=False)
    rng = np.random.default_rng(5)
    surf = np.empty((1, 3, 3, 3, 4))
    surf[..., 0] = rng.uniform(0.0, 1.0, size=(1, 3, 3, 3))
    surf[..., 1:3] = 5.0
    surf[..., 3] = 1.0
    surf[0, 1, 1, 1, 0], surf[0, 1, 1, 1, 3] = 50.0, 0.5
    eps = Episodes(slope=np.zeros((1, 3)), slip_ratio=np.full((1, 3), 0.1), flats=[None],
                   start=np.array([[0.1, 1.0]]))
    return setup, lattice, eps, surf


def test_the_edge_search_counts_the_better_judgement_and_says_where_its_path_passes():
    setup, lattice, eps, surf = _planted_edge()
    nodes = list(itertools.product(range(3), range(3)))

    def value(path, judge_run: bool) -> float:
        total = 0.0
        for t, (i, l) in enumerate(path):
            v = surf[0, t, i, l].copy()
            if v[3] == 0.5:
                v[3] = 1.0 if judge_run else 0.0
            r, _, _ = rules_at(setup, v[None], eps.slope[0, t:t + 1], eps.slip_ratio[0, t:t + 1],
                               lattice.eccentricity[[i]], lattice.hook_height[[l]])
            total += float(r[0])
        return total

    best_run = max(value(p, True) for p in itertools.product(nodes, repeat=3))
    avoid = max(value(p, False) for p in itertools.product(nodes, repeat=3)
                if surf[0, 1, p[1][0], p[1][1], 3] != 0.5)
    b = lower(setup, lattice, eps, surf, edges="best")
    a = lower(setup, lattice, eps, surf)
    assert b.value[0] == pytest.approx(best_run, abs=1e-12) and b.on_edge[0]
    assert a.value[0] == pytest.approx(avoid, abs=1e-12) and a.on_edge is None
    assert a.value[0] < b.value[0]
    with pytest.raises(ValueError, match="'avoid' or 'best'"):
        lower(setup, lattice, eps, surf, edges="maybe")
