"""Train an SB3 agent on a SlopeTraction env (defaults: PPO, SlopeTraction-v0,
agents/config/zoo/ppo.yml).

    python train.py                                  # the default run, < 5 min on 2 CPU cores
    python train.py --seed 0 1 2                     # three seeds, for IQM aggregation
    python train.py --resume                         # continue an interrupted run exactly
    python train.py --env-kwargs                     # train on the env as registered
    python train.py --algo ppo_lagrangian --env SlopeTractionStable-v0   # PPO-Lagrangian
    python train.py --budgets 10000 30000 100000     # + the benchmark suite at those steps
    tensorboard --logdir runs                        # watch it

Writes runs/<algo>/<env>/seed_<s>/{model.zip, vecnormalize.json, config.yml,
evaluations.json, learning_curve.png, checkpoints/, tb/} (and budget_evaluations.json with
--budgets); a run folder is locked while it
is written. The flags are the fields of agents.training.train_config.TrainConfig; the logic
lives in agents.training.trainer.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time

from agents.config.expressions import HyperparamsError
from agents.environments import parse_env_kwargs
from agents.runs.files import ModelLoadError, load_history
from agents.runs.lock import RunLockedError
from agents.training.train_config import TrainConfig, config_argument_parser
from agents.training.trainer import RunExistsError, RunFinished, train


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    return config_argument_parser(__doc__).parse_args(argv)


def _error(exc: BaseException | str) -> int:
    print(f"train.py: error: {' '.join(str(exc).split())}", file=sys.stderr)
    return 2


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        env_kwargs = None if args.env_kwargs is None else parse_env_kwargs(args.env_kwargs)
    except ValueError as exc:
        return _error(exc)
    histories = {}
    fields = {f.name for f in dataclasses.fields(TrainConfig)}
    for seed in args.seed:
        values = {k: v for k, v in vars(args).items() if k in fields}
        values.update(seed=seed, env_kwargs=None if env_kwargs is None else dict(env_kwargs))
        cfg = TrainConfig(**values)
        start = time.perf_counter()
        try:
            run_dir = train(cfg)
        except RunFinished as exc:
            print(f"train.py: {exc}")
            continue
        except (RunExistsError, RunLockedError, ModelLoadError, HyperparamsError,
                ValueError) as exc:
            return _error(exc)
        except OSError as exc:  # a full disk, a folder made read-only meanwhile
            return _error(f"{exc}; every checkpoint saved before is kept (rerun with --resume "
                          "once the problem is fixed)")
        history = load_history(run_dir)
        histories[f"seed {seed}"] = history
        last = history[-1] if history else {}
        score = last.get("normalized_score", last.get("mean_return", float("nan")))
        print(f"seed {seed}: {run_dir} ({time.perf_counter() - start:.0f} s, "
              f"{last.get('timesteps', 0)} steps, held-out score {score:.4f})")
    if len(histories) > 1:
        from agents.evaluation.plots import plot_learning_curves
        from slope_env.atomic import atomic_write

        path = args.output_dir / args.algo / args.env_id / "learning_curves.png"
        try:
            atomic_write(path, lambda tmp: plot_learning_curves(
                histories, tmp, title=f"{args.algo.upper()} on {args.env_id}"))
        except OSError as exc:
            return _error(exc)
        print(f"learning curves: {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
