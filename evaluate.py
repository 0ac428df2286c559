"""Benchmark trained models and baselines against the analytical optimum.

    python evaluate.py                               # the default train.py model(s) + baselines
    python evaluate.py --model path/to/model.zip     # any trained model + baselines
    python evaluate.py --baselines greedy_oracle paper_rule  # baselines only
    python evaluate.py --quick                       # a smoke test: 20 episodes, coarse map

A model is read as data, never unpickled: model.zip with the config.yml and
vecnormalize.json of its run folder (docs/security.md). Every argument and every model is
checked before any work; a problem is an error with exit code 2 and nothing is written.
Writes report.json, report.md, policy_map_<agent>.png (every trained model and the oracle)
and episode_trace.png to runs/<algo>/<env>/eval/ (runs/eval/<env>/ for baselines only or
several algorithms; or --output) and prints the table. Logic: agents/evaluation/report.py.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from agents.config.algorithms import ALGORITHMS, DEFAULT_ALGO
from agents.controllers.baselines import BASELINES
from agents.controllers.fitted_rule import FittedRuleError, load_rule
from agents.environments import (
    DEFAULT_ENV_ID,
    check_env_id,
    check_env_kwargs,
    is_slope_env,
    parse_env_kwargs,
)
from agents.evaluation.report import (
    Benchmark,
    acceptance_line,
    acceptance_text,
    load_models,
    markdown_table,
    run_benchmark,
    write_report,
)
from agents.runs.files import MODEL_FILE, ModelLoadError, check_output_folder

QUICK_EPISODES = 20
QUICK_MAP = (5, 7)  # slopes x slips


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--env", default=DEFAULT_ENV_ID, help="env id (default %(default)s)")
    p.add_argument("--model", type=Path, nargs="*", default=None,
                   help="model.zip file(s) or run folder(s) (default: "
                        "runs/<algo>/<env>/seed_*/model.zip)")
    p.add_argument("--runs", type=Path, default=Path("runs"),
                   help="where train.py wrote its runs (default runs)")
    p.add_argument("--baselines", nargs="*", default=None, choices=sorted(BASELINES),
                   help="baselines to include (default: all)")
    p.add_argument("--episodes", type=int, default=None,
                   help=f"benchmark-suite episodes, >= 1 (default {Benchmark.n_episodes}; "
                        f"--quick {QUICK_EPISODES})")
    p.add_argument("--quick", action="store_true",
                   help=f"a smoke test: {QUICK_EPISODES} episodes, a {QUICK_MAP[0]} x "
                        f"{QUICK_MAP[1]} policy map; the report says it is not for citation")
    p.add_argument("--output", type=Path, default=None,
                   help="report folder (default runs/<algo>/<env>/eval for the models of one\n"
                        "algorithm, runs/eval/<env> for baselines only or several)")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
                   help="env keyword arguments for the suite (default: the env as registered)")
    p.add_argument("--seed", type=int, default=0, help="bootstrap seed (default 0)")
    p.add_argument("--no-normalization", action="store_true",
                   help="a model.zip with no config.yml and no vecnormalize.json beside it\n"
                        "(an SB3 zip trained elsewhere) was trained without normalisation;\n"
                        "without this flag such a model is refused")
    p.add_argument("--algo", default=DEFAULT_ALGO, choices=sorted(ALGORITHMS),
                   help="algorithm of a model without config.yml (default %(default)s;\n"
                        "a run folder's config.yml records its own)")
    return p.parse_args(argv)


def check_arguments(args: argparse.Namespace) -> dict[str, Any]:
    """Every argument checked before any work; returns the suite's env keywords."""
    if args.episodes is not None and args.episodes < 1:
        raise ValueError(f"--episodes {args.episodes}: the suite needs at least 1 episode")
    check_env_id(args.env)
    if not is_slope_env(args.env):
        raise ValueError(f"--env {args.env}: not a SlopeTraction env; the scores need the "
                         "task's optimum, which only slope_env's ids have")
    env_kwargs = parse_env_kwargs(args.env_kwargs)
    check_env_kwargs(args.env, env_kwargs)
    if args.output is not None:
        check_output_folder(args.output)
    return env_kwargs


def output_folder(args: argparse.Namespace, models: dict[str, Any]) -> Path:
    """``--output``, else ``<runs>/<algo>/<env>/eval`` for the models of one algorithm and
    ``<runs>/eval/<env>`` for baselines only or several algorithms."""
    if args.output is not None:
        return args.output
    algos = {getattr(m, "algo", None) for m in models.values()}
    if len(algos) == 1 and None not in algos:
        return args.runs / str(algos.pop()) / args.env / "eval"
    return args.runs / "eval" / args.env


def model_paths(args: argparse.Namespace) -> list[Path]:
    if args.model is not None:
        return list(args.model)
    return sorted(args.runs.glob(f"*/{args.env}/seed_*/{MODEL_FILE}"))


def load_agents(paths: list[Path], args: argparse.Namespace, env_kwargs: dict[str, Any]
                ) -> dict[str, Any]:
    """Load every model (raising ModelLoadError before anything runs), named by algorithm."""
    return load_models(paths, args.env, env_kwargs, no_normalization=args.no_normalization,
                       algo=args.algo)


def _error(exc: BaseException | str) -> int:
    print(f"evaluate.py: error: {' '.join(str(exc).split())}", file=sys.stderr)
    return 2


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    start = time.perf_counter()
    try:
        env_kwargs = check_arguments(args)
    except ValueError as exc:
        return _error(exc)
    if "fitted_rule" in (BASELINES if args.baselines is None else args.baselines):
        try:  # a missing or damaged rule is one line before any episode, not a traceback
            load_rule(args.env)
        except FittedRuleError as exc:
            return _error(f"--env {args.env}: {exc}")
    paths = model_paths(args)
    if not paths and args.model is None and args.baselines is None:
        return _error(f"no trained model under {args.runs}/<algo>/{args.env}/seed_*/"
                      f"{MODEL_FILE}; run `python train.py` first, pass --model, or pass "
                      "--baselines")
    try:  # everything is loaded and checked before anything is written
        models = load_agents(paths, args, env_kwargs)
        out_dir = output_folder(args, models)
        check_output_folder(out_dir)
    except (ModelLoadError, ValueError) as exc:
        return _error(exc)
    episodes = args.episodes or (QUICK_EPISODES if args.quick else Benchmark.n_episodes)
    grid = dict(zip(("n_slopes", "n_slips"), QUICK_MAP, strict=True)) if args.quick else {}
    bench = Benchmark(env_id=args.env, n_episodes=episodes, env_kwargs=env_kwargs,
                      smoke_test=args.quick, **grid)
    out = run_benchmark(bench, models, args.baselines, seed=args.seed)
    try:
        written = write_report(out, out_dir)
    except OSError as exc:
        return _error(exc)
    print(markdown_table(out["report"]))
    accepted = out["report"].get("acceptance", {})
    if accepted:
        print(f"\nAcceptance: {acceptance_text()}")
    for name, acc in accepted.items():
        print(acceptance_line(name, acc, out["report"]["agents"][name]["policy_map"]))
    print(f"wrote {', '.join(str(p) for p in written)} ({time.perf_counter() - start:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
