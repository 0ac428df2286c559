"""The dead-band controller, and what it is worth on the energy experiment
(docs/experiments.md, "Energy")."""

from __future__ import annotations

import numpy as np
import pytest

import slope_env
from agents.controllers.baselines import DeadBandAgent, PaperRuleAgent, make_baseline
from agents.environments import make_env
from agents.evaluation.experiment_search import MARGIN_SEEDS, dead_band_oracle
from agents.evaluation.rollouts import EnvPool

ENERGY = slope_env.EXPERIMENTS["energy"]


@pytest.fixture(scope="module")
def env():
    env = make_env(ENERGY)
    yield env
    env.close()


def test_an_axis_holds_inside_its_band_and_steers_outside_it(env):
    paper = PaperRuleAgent(env)  # targets e = 1/6, H = 35 cm
    agent = DeadBandAgent(paper, eccentricity_band=0.01, hook_height_band=2.0)
    obs = np.array([[0.0, 0.2, 1 / 6 - 0.005, 34.0],   # both inside: hold
                    [0.0, 0.2, 1 / 6 - 0.02, 30.0],    # both outside: as the paper's rule
                    [0.0, 0.2, 1 / 6 + 0.005, 30.0]])  # e inside, H outside
    actions, _ = agent.predict(obs)
    steered, _ = paper.predict(obs)
    np.testing.assert_array_equal(actions[0], [0.0, 0.0])
    np.testing.assert_array_equal(actions[1], steered[1])
    assert actions[2, 0] == 0.0 and actions[2, 1] == steered[2, 1]


def test_a_band_of_zero_is_the_agent_itself(env):
    oracle = make_baseline("greedy_oracle", env)
    obs, _ = env.reset(seed=5)
    rng = np.random.default_rng(0)
    for _ in range(5):
        obs, *_ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        np.testing.assert_array_equal(DeadBandAgent(oracle, 0.0, 0.0).predict(obs)[0],
                                      oracle.predict(obs)[0])


@pytest.mark.parametrize("bands", [(-0.01, 1.0), (0.01, np.nan), (np.inf, 0.0)])
def test_bad_bands_are_refused(env, bands):
    with pytest.raises(ValueError, match="bands"):
        DeadBandAgent(PaperRuleAgent(env), *bands)


def test_on_the_energy_experiment_a_dead_band_beats_the_greedy_chase():
    """Moves cost energy there: the greedy oracle, which chases the optimum of every
    reading, returns less than the same oracle holding while its target is within half a
    rate (training seeds; on the id's detents a command under half a detent, an eighth of
    the e rate, holds already)."""
    seeds = MARGIN_SEEDS[:8]
    pool = EnvPool(ENERGY, len(seeds))
    try:
        chase, held = (sum(float(e.rewards.sum()) for e in pool.run(
            dead_band_oracle(pool.envs[0], band), seeds)) for band in (0.0, 0.5))
    finally:
        pool.close()
    assert held > chase + 0.5, (held, chase)
