"""Minari datasets of SlopeTraction rollouts: a baseline's or a trained agent's.

::

    python -m agents.datasets --env SlopeTraction-v0 --agent greedy_oracle --episodes 100 \\
        --dataset-id slope_env/traction/oracle-v0
    python -m agents.datasets --model runs/ppo/SlopeTraction-v0/seed_0 --episodes 100 \\
        --dataset-id slope_env/traction/ppo-v0

Each episode is one ``reset(seed=seed + k)`` of the env as registered (plus
``--env-kwargs``) stepped to its end by the agent through ``minari.DataCollector`` with
``record_infos=True``: observations, actions, rewards, terminations, truncations and every
``info`` key of every step (the env puts every key on every step, ``termination_reason``
``""`` where the step does not terminate, so the recorded structure never changes). The
dataset goes to ``$MINARI_DATASETS_PATH`` (Minari's default ``~/.minari/datasets``;
``--datasets-path`` sets it) and reads back with ``minari.load_dataset(dataset_id)``.

Seeds: ``DATASET_SEED_BASE + k`` by default (3 000 000 + k), apart from the training,
held-out and benchmark-suite seeds of :mod:`agents.environments`, so that an offline learner
trained on a dataset is not scored on the episodes it was trained on.

Trained agents are loaded by :func:`agents.runs.loading.load_trained_agent` (nothing
unpickled); a recurrent policy's state is carried across steps and restarted at each
episode. Needs the ``datasets`` extra (``pip install -e '.[datasets]'``): Minari 0.5's
``DataCollector`` assembles episodes with jax's tree utilities (``minari[create]``) and
stores them as HDF5 (``minari[hdf5]``, h5py); see docs/integrations.md.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from agents.controllers.baselines import BASELINES, make_baseline
from agents.environments import (
    DEFAULT_ENV_ID,
    check_env_id,
    check_env_kwargs,
    parse_env_kwargs,
    register_envs,
)
from agents.runs.files import check_output_folder

DATASET_SEED_BASE = 3_000_000
DEFAULT_DATA_FORMAT = "hdf5"


class DatasetError(RuntimeError):
    """A dataset cannot be written (missing package, id taken, bad arguments)."""


def _import_minari():
    try:
        import minari
        from minari import DataCollector
    except ImportError as exc:  # pragma: no cover - depends on the extras installed
        raise DatasetError(
            f"writing a Minari dataset needs the minari package ({exc}); install the "
            "extra: pip install -e '.[datasets]'"
        ) from exc
    return minari, DataCollector


def collect_dataset(
    env_id: str,
    agent: Any,
    dataset_id: str,
    episodes: int,
    *,
    seed: int = DATASET_SEED_BASE,
    env_kwargs: dict[str, Any] | None = None,
    algorithm_name: str | None = None,
    description: str | None = None,
    data_format: str = DEFAULT_DATA_FORMAT,
    overwrite: bool = False,
    env: gym.Env | None = None,
):
    """Roll ``agent`` out for ``episodes`` seeded episodes and write them as a Minari dataset.

    ``agent`` has ``predict(obs, state=None, episode_start=None, deterministic=True)``
    (a baseline, a :class:`~agents.runs.loading.TrainedAgent`, an SB3 model); ``env`` the env
    it was built for (the oracle reads that env's table, which the random-soil task
    changes per episode), made from ``env_id`` and ``env_kwargs`` when None, and closed
    at the end. Returns the ``minari.MinariDataset``. Raises :class:`DatasetError` if
    ``dataset_id`` exists (unless ``overwrite``) or is malformed, or an argument is out
    of range.
    """
    minari, DataCollector = _import_minari()
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise DatasetError(f"episodes={episodes!r}: needs an int >= 1")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise DatasetError(f"seed={seed!r}: needs an int >= 0")
    _check_dataset_id(dataset_id)
    if dataset_id in minari.list_local_datasets():
        if not overwrite:
            raise DatasetError(
                f"dataset {dataset_id!r} already exists in {_datasets_root()}: pass "
                "--overwrite (overwrite=True) to replace it, or choose another id/version"
            )
        minari.delete_dataset(dataset_id)
    register_envs()
    env_kwargs = dict(env_kwargs or {})
    if env is None:
        env = gym.make(env_id, **env_kwargs)
    collector = DataCollector(env, record_infos=True, data_format=data_format)
    try:
        for k in range(episodes):
            obs, _ = collector.reset(seed=seed + k)
            state, start = None, np.ones(1, dtype=bool)
            done = False
            while not done:
                action, state = agent.predict(obs[None], state=state, episode_start=start,
                                              deterministic=True)
                start = np.zeros(1, dtype=bool)
                obs, _, terminated, truncated, _ = collector.step(np.asarray(action)[0])
                done = terminated or truncated
        name = algorithm_name or getattr(agent, "name", type(agent).__name__)
        spec = gym.spec(env_id)  # the evaluation env: as registered, plus env_kwargs
        spec = dataclasses.replace(spec, kwargs={**spec.kwargs, **env_kwargs})
        return collector.create_dataset(
            dataset_id=dataset_id,
            eval_env=spec,
            algorithm_name=str(name),
            author="slope_env",
            author_email="-",
            code_permalink="agents/datasets.py",
            description=description or _description(env_id, env_kwargs, name, episodes, seed),
        )
    finally:
        collector.close()


def _check_dataset_id(dataset_id: str) -> None:
    """Refuse a malformed id before collecting (Minari checks it only when writing)."""
    from minari.dataset.minari_dataset import parse_dataset_id

    try:
        parse_dataset_id(dataset_id)
    except (ValueError, TypeError) as exc:
        raise DatasetError(
            f"dataset id {dataset_id!r} is malformed: Minari ids are "
            "(namespace/)name-vN, e.g. slope_env/traction/oracle-v0"
        ) from exc


def _description(env_id: str, env_kwargs: dict[str, Any], name: str, episodes: int,
                 seed: int) -> str:
    kw = f" with {env_kwargs}" if env_kwargs else ""
    return (f"{episodes} episodes of {env_id}{kw} (reset seeds {seed}..{seed + episodes - 1}) "
            f"driven by the {name} agent of slope_env; infos recorded on every step "
            "(T_D, the optimum, regret, cost, loads, sinkages, termination_reason).")


def _datasets_root() -> str:
    return os.environ.get("MINARI_DATASETS_PATH",
                          os.path.join(os.path.expanduser("~"), ".minari", "datasets"))


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="python -m agents.datasets", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--env", default=DEFAULT_ENV_ID, help="env id (default %(default)s)")
    who = p.add_mutually_exclusive_group()
    who.add_argument("--agent", choices=sorted(BASELINES), default=None,
                     help="a baseline agent (default greedy_oracle, unless --model)")
    who.add_argument("--model", type=Path, default=None,
                     help="a trained run folder or its model.zip (loaded by the safe loader)")
    p.add_argument("--episodes", type=int, default=100, help="episodes (default %(default)s)")
    p.add_argument("--dataset-id", required=True,
                   help="Minari id, (namespace/)name-vN, e.g. slope_env/traction/oracle-v0")
    p.add_argument("--seed", type=int, default=DATASET_SEED_BASE,
                   help="episode k resets with seed + k (default %(default)s)")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
                   help="env constructor keywords (values parsed as YAML)")
    p.add_argument("--datasets-path", type=Path, default=None,
                   help="root folder of the datasets (sets $MINARI_DATASETS_PATH)")
    p.add_argument("--data-format", default=DEFAULT_DATA_FORMAT, choices=["hdf5", "arrow"],
                   help="Minari storage (default %(default)s; arrow needs pyarrow)")
    p.add_argument("--no-normalization", action="store_true",
                   help="with --model: an SB3 zip without config.yml trained unnormalised")
    p.add_argument("--overwrite", action="store_true", help="replace an existing dataset id")
    return p.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        check_env_id(args.env)
        env_kwargs = parse_env_kwargs(args.env_kwargs)
        check_env_kwargs(args.env, env_kwargs)
        if args.episodes < 1:
            raise DatasetError(f"--episodes {args.episodes}: needs at least 1 episode")
        if args.seed < 0:
            raise DatasetError(f"--seed {args.seed}: needs a seed >= 0")
        if args.datasets_path is not None:
            check_output_folder(args.datasets_path, "--datasets-path")
            os.environ["MINARI_DATASETS_PATH"] = str(args.datasets_path.resolve())
        env = gym.make(args.env, **env_kwargs)
        if args.model is not None:
            from agents.runs.files import ModelLoadError
            from agents.runs.loading import load_trained_agent

            try:
                agent = load_trained_agent(args.model, env,
                                           no_normalization=args.no_normalization)
            except ModelLoadError as exc:
                raise DatasetError(str(exc)) from exc
            name = agent.algo
        else:
            name = args.agent or "greedy_oracle"
            agent = make_baseline(name, env, seed=args.seed)
        dataset = collect_dataset(args.env, agent, args.dataset_id, args.episodes,
                                  seed=args.seed, env_kwargs=env_kwargs, algorithm_name=name,
                                  data_format=args.data_format, overwrite=args.overwrite,
                                  env=env)
    except (DatasetError, ValueError, OSError, gym.error.Error) as exc:
        print(f"python -m agents.datasets: error: {' '.join(str(exc).split())}",
              file=sys.stderr)
        return 2
    print(f"wrote {args.dataset_id}: {dataset.total_episodes} episodes, "
          f"{dataset.total_steps} steps, in {_datasets_root()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
