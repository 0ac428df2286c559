"""Zoo-format expressions are parsed into data, never evaluated; the Zoo's own style parses."""

from __future__ import annotations

import pytest
import torch
import torch.nn as nn
import yaml

from agents.config.expressions import HyperparamsError, parse_expression
from agents.config.hyperparams import parse_hyperparams

# entries in the style of rl-baselines3-zoo/hyperparams/{ppo,a2c}.yml
ZOO = """\
HalfCheetahBulletEnv-v0: &pybullet-defaults
  normalize: true
  n_envs: 16
  policy: 'MlpPolicy'
  n_timesteps: !!float 2e6
  batch_size: 128
  n_steps: 512
  gamma: 0.99
  gae_lambda: 0.9
  n_epochs: 20
  ent_coef: 0.0
  sde_sample_freq: 4
  max_grad_norm: 0.5
  vf_coef: 0.5
  learning_rate: !!float 3e-5
  use_sde: True
  clip_range: 0.4
  policy_kwargs: "dict(log_std_init=-2,
                       ortho_init=False,
                       activation_fn=nn.ReLU,
                       net_arch=dict(pi=[256, 256], vf=[256, 256])
                       )"
MountainCarContinuous-v0:
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_envs: 1
  policy: 'MlpPolicy'
  n_timesteps: !!float 20000
  batch_size: 256
  n_steps: 8
  gamma: 0.9999
  learning_rate: !!float 7.77e-05
  ent_coef: 0.00429
  clip_range: 0.1
  n_epochs: 10
  gae_lambda: 0.9
  max_grad_norm: 5
  vf_coef: 0.19
  use_sde: True
  policy_kwargs: "dict(log_std_init=-3.29, ortho_init=False)"
LunarLander-v2:
  n_envs: 16
  policy: 'MlpPolicy'
  n_timesteps: !!float 1e6
  learning_rate: lin_2.5e-4
  clip_range: lin_0.1
  policy_kwargs: "dict(optimizer_class=th.optim.AdamW, optimizer_kwargs=dict(eps=1e-5),
                       activation_fn=nn.Tanh, net_arch=[64, 64])"
"""


def test_zoo_entries_parse():
    entries = yaml.safe_load(ZOO)
    cheetah = parse_hyperparams("HalfCheetahBulletEnv-v0", entries["HalfCheetahBulletEnv-v0"])
    assert cheetah.algo_kwargs["policy_kwargs"] == {
        "log_std_init": -2, "ortho_init": False, "activation_fn": nn.ReLU,
        "net_arch": {"pi": [256, 256], "vf": [256, 256]}}
    assert cheetah.normalize and cheetah.normalize_kwargs == {"gamma": 0.99}
    car = parse_hyperparams("MountainCarContinuous-v0", entries["MountainCarContinuous-v0"])
    assert car.normalize_kwargs == {"norm_obs": True, "norm_reward": False, "gamma": 0.9999}
    lander = parse_hyperparams("LunarLander-v2", entries["LunarLander-v2"])
    kw = lander.algo_kwargs["policy_kwargs"]
    assert kw["optimizer_class"] is torch.optim.AdamW and kw["activation_fn"] is nn.Tanh
    assert kw["optimizer_kwargs"] == {"eps": 1e-5}
    assert lander.algo_kwargs["clip_range"](0.5) == pytest.approx(0.05)


def test_rmsproptflike_of_the_zoos_a2c():
    from stable_baselines3.common.sb2_compat.rmsprop_tf_like import RMSpropTFLike

    hp = parse_hyperparams("X-v0", {"policy_kwargs": "dict(optimizer_class=RMSpropTFLike, "
                                                      "optimizer_kwargs=dict(alpha=0.99))"},
                           algo="a2c")
    assert hp.algo_kwargs["policy_kwargs"]["optimizer_class"] is RMSpropTFLike


@pytest.mark.parametrize("normalize, expected", [
    ({"norm_obs": True, "norm_reward": False}, {"norm_obs": True, "norm_reward": False}),
    ("dict(norm_obs=False, clip_obs=5.0)", {"norm_obs": False, "clip_obs": 5.0}),
    (True, {}),
])
def test_normalize_mappings_are_honoured(normalize, expected):
    """A mapping means "normalise, with these VecNormalize keywords" - not just True."""
    hp = parse_hyperparams("X-v0", {"normalize": normalize})
    assert hp.normalize is True and hp.normalize_kwargs == expected


def test_normalize_kwargs_reach_vecnormalize(tmp_path):
    from agents.environments import make_training_env

    hp = parse_hyperparams("Pendulum-v1", {"normalize": {"norm_reward": False, "clip_obs": 3.0}})
    venv = make_training_env("Pendulum-v1", 1, 0, normalize=hp.normalize,
                             normalize_kwargs=hp.normalize_kwargs)
    assert (venv.norm_reward, venv.clip_obs) == (False, 3.0)
    venv.close()


@pytest.mark.parametrize("text", [
    "dict(net_arch=[8]) if nn.functional.torch.os.system('touch x')==0 else dict()",
    "nn.functional.torch.os.system('touch x')",
    "__import__('os').system('touch x')",
    "dict(a=nn.ReLU.__subclasses__())",
    "dict(a=().__class__.__base__)",
    "[x for x in ()]",
    "dict(a=(lambda: 1)())",
    "dict(a=1 + 1)",
    "dict(**{'a': 1})",
    "dict(a=nn.Module)",
    "dict(a=torch.load)",
    "dict(a=open)",
    "dict(a=b'bytes')",
    "dict(a=nn.ReLU())",
    "dict(a=[1][0])",
    "dict(a=f'{1}')",
])
def test_code_is_refused_naming_the_key(text):
    with pytest.raises(HyperparamsError, match="policy_kwargs: .*not allowed"):
        parse_hyperparams("X-v0", {"policy_kwargs": text})


def test_other_kwargs_keys_and_normalize_go_through_the_parser():
    for key in ("normalize", "rollout_buffer_kwargs"):
        with pytest.raises(HyperparamsError, match=f"{key}: .*not allowed"):
            parse_hyperparams("X-v0", {key: "dict(a=__import__('os'))"})
    with pytest.raises(HyperparamsError, match="looks like an expression"):
        parse_hyperparams("X-v0", {"gamma": "__import__('os').getpid()"})


def test_literals():
    assert parse_expression("dict(a=-1.5e-3, b=(1, 2), c=None, d=True, e='s', f=+2)", "k") == {
        "a": -1.5e-3, "b": (1, 2), "c": None, "d": True, "e": "s", "f": 2}
    with pytest.raises(HyperparamsError, match="not a valid expression"):
        parse_expression("dict(a=", "k")


def test_any_literal_structure_round_trips():
    """Every nest of literals, lists, tuples and dicts parses back to itself."""
    from hypothesis import given, settings
    from hypothesis import strategies as st

    scalars = (st.integers(-10**6, 10**6) | st.floats(allow_nan=False, allow_infinity=False)
               | st.booleans() | st.none() | st.text(max_size=8))
    values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=4)
                          | st.tuples(inner, inner)
                          | st.dictionaries(st.text(max_size=6), inner, max_size=4),
                          max_leaves=12)

    @settings(max_examples=200, deadline=None)
    @given(values)
    def round_trip(value):
        assert parse_expression(repr(value), "k") == value

    round_trip()


def test_dict_calls_round_trip_with_identifier_keys():
    import keyword

    from hypothesis import given, settings
    from hypothesis import strategies as st

    keys = st.from_regex(r"[a-z_][a-z0-9_]{0,6}", fullmatch=True).filter(
        lambda k: not keyword.iskeyword(k))

    numbers = st.integers() | st.floats(allow_nan=False, allow_infinity=False)

    @settings(max_examples=100, deadline=None)
    @given(st.dictionaries(keys, numbers, max_size=5))
    def round_trip(mapping):
        text = "dict(" + ", ".join(f"{k}={v!r}" for k, v in mapping.items()) + ")"
        assert parse_expression(text, "k") == mapping

    round_trip()
