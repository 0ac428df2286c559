"""The fitted rule: it reads the observation alone, its constants file is data that
round-trips and refuses damage, a refit reproduces the committed constants, and it beats
the paper's rule on held-out episodes of every registered id."""

import dataclasses

import numpy as np
import pytest
import yaml

from agents.controllers.baselines import BASELINES, FittedRuleAgent, make_baseline
from agents.controllers.fit_rule import fit_rule
from agents.controllers.fitted_rule import (
    FITTED_RULES_FILE,
    FittedRuleError,
    FrontLoadLineRule,
    HookSwitchRule,
    load_rule,
    read_rules_file,
    rule_from_data,
    rule_to_data,
    write_rules_file,
)
from agents.environments import HELDOUT_SEED_BASE, make_env
from agents.evaluation.rollouts import EnvPool
from agents.evaluation.suite import evaluate_on_suite, suite_seeds
from slope_env.envs.registration import ENV_IDS


def test_every_registered_id_has_a_valid_entry():
    rules = read_rules_file()
    for env_id in ENV_IDS:
        rule = load_rule(env_id)
        assert rule_from_data(rule_to_data(rule), env_id) == rule
        assert rules[env_id]["fit"]["seeds"][1] < 100_000  # training seeds only
    assert "fitted_rule" in BASELINES


def test_the_file_round_trips(tmp_path):
    path = tmp_path / "rules.yml"
    rules = {env_id: load_rule(env_id) for env_id in ENV_IDS}
    write_rules_file({k: {**rule_to_data(r), "fit": {"seeds": [0, 1]}} for k, r in
                      rules.items()}, path)
    assert {k: load_rule(k, path) for k in ENV_IDS} == rules


@pytest.mark.parametrize("damage, message", [
    (lambda d: d["rules"].pop("SlopeTraction-v0"), "no fitted rule for 'SlopeTraction-v0'"),
    (lambda d: d["rules"]["SlopeTraction-v0"].update(eccentricity=float("nan")), "eccentricity"),
    (lambda d: d["rules"]["SlopeTraction-v0"].update(switch_slope=[]), "switch_slope"),
    (lambda d: d["rules"]["SlopeTraction-v0"].update(form="neural_net"), "form"),
    (lambda d: d.update(format="other/1"), "not a fitted-rules file"),
])
def test_a_damaged_or_missing_entry_is_a_one_line_error(tmp_path, damage, message):
    data = yaml.safe_load(FITTED_RULES_FILE.read_text(encoding="utf-8"))
    damage(data)
    path = tmp_path / "rules.yml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    with pytest.raises(FittedRuleError, match=message) as err:
        load_rule("SlopeTraction-v0", path)
    assert str(path) in str(err.value) and "\n" not in str(err.value)
    (tmp_path / "bad.yml").write_text("rules: [", encoding="utf-8")
    with pytest.raises(FittedRuleError, match="cannot be read as YAML"):
        load_rule("SlopeTraction-v0", tmp_path / "bad.yml")


def test_the_rule_reads_the_observation_alone():
    env = make_env("SlopeTractionRandomSoil-v0")
    agent = make_baseline("fitted_rule", env)
    obs = np.array([[0.02, 0.3, 0.1, 10.0], [0.15, 0.06, 0.0, 35.0], [0.0, 0.05, 1 / 6, 0.0]])
    first = agent.predict(obs)[0]
    for seed in (HELDOUT_SEED_BASE, HELDOUT_SEED_BASE + 7):  # other episodes, other soils
        env.reset(seed=seed)
        np.testing.assert_array_equal(agent.predict(obs)[0], first)
    np.testing.assert_array_equal(FittedRuleAgent(make_env("SlopeTractionRandomSoil-v0"))
                                  .predict(obs)[0], first)
    env.close()


def test_the_forms_targets():
    switch = HookSwitchRule(1 / 6, 35.0, 0.0, (0.05, 0.1))  # m0 = 0.05 + 0.1 slip
    e, h = switch.targets(np.array([0.05, 0.08]), np.array([0.2, 0.2]))
    np.testing.assert_allclose(e, 1 / 6)
    np.testing.assert_array_equal(h, [35.0, 0.0])
    line = FrontLoadLineRule(20.0, (0.3, -0.1), (-0.02,))  # e = 0.3 - 0.1 slip - 0.02 m
    e, h = line.targets(np.array([0.1]), np.array([0.2]))
    np.testing.assert_allclose(e, [0.3 - 0.02 - 0.002])
    np.testing.assert_array_equal(h, [20.0])


@pytest.mark.parametrize("env_id", [i for i in ENV_IDS
                                    if load_rule(i).form == "hook_switch"])
def test_refitting_reproduces_the_committed_constants(env_id):
    rule, _ = fit_rule(env_id)
    committed = load_rule(env_id)
    assert type(rule) is type(committed)
    for field in dataclasses.fields(rule):
        np.testing.assert_allclose(getattr(rule, field.name), getattr(committed, field.name),
                                   rtol=1e-9, atol=1e-12)


def test_the_front_load_fit_is_deterministic():
    # the full fit tries 39 lines (about 40 s); on 64 episodes a round it shows that the
    # same seeds give the same constants
    env_id = next(i for i in ENV_IDS if load_rule(i).form == "front_load_line")
    a, b = fit_rule(env_id, n_episodes=64), fit_rule(env_id, n_episodes=64)
    assert a == b and a[0].form == "front_load_line"


@pytest.mark.parametrize("env_id", list(ENV_IDS))
def test_the_fitted_rule_beats_the_paper_rule_on_held_out_episodes(env_id):
    pool = EnvPool(env_id, 8)
    seeds = suite_seeds(8, base=HELDOUT_SEED_BASE)
    try:
        fitted, paper = (evaluate_on_suite(make_baseline(name, pool.envs[0]), name, pool, seeds)
                         for name in ("fitted_rule", "paper_rule"))
        limit = pool.envs[0].unwrapped.cost_limit
    finally:
        pool.close()
    assert fitted.total_return > paper.total_return
    if limit is not None:
        assert np.all(fitted.costs <= limit)
