"""Benchmark trained models and baselines against the analytical optimum.

    python evaluate.py                               # the default train.py model(s) + baselines
    python evaluate.py --model path/to/model.zip     # any trained model + baselines
    python evaluate.py --baselines oracle paper_rule # baselines only

Writes report.json, report.md, policy_map_*.png and episode_trace.png to
runs/ppo/<env>/eval/ (or --output) and prints the table. Logic: agents/report.py.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from agents.baselines import BASELINES
from agents.envs import DEFAULT_ENV_ID, parse_env_kwargs
from agents.loading import MODEL_FILE, ModelLoadError
from agents.report import Benchmark, load_models, markdown_table, run_benchmark, write_report


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--env", default=DEFAULT_ENV_ID, help="env id (default %(default)s)")
    p.add_argument("--model", type=Path, nargs="*", default=None,
                   help="model.zip file(s) (default: runs/ppo/<env>/seed_*/model.zip)")
    p.add_argument("--runs", type=Path, default=Path("runs"),
                   help="where train.py wrote its runs (default runs)")
    p.add_argument("--baselines", nargs="*", default=None, choices=sorted(BASELINES),
                   help="baselines to include (default: all)")
    p.add_argument("--episodes", type=int, default=Benchmark.n_episodes,
                   help="benchmark-suite episodes (default %(default)s)")
    p.add_argument("--output", type=Path, default=None,
                   help="report folder (default runs/ppo/<env>/eval)")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
                   help="env keyword arguments for the suite (default: the env as registered)")
    p.add_argument("--seed", type=int, default=0, help="bootstrap seed (default 0)")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    start = time.perf_counter()
    run_root = args.runs / "ppo" / args.env
    if args.model is not None:
        paths = list(args.model)
    else:
        paths = sorted(run_root.glob(f"seed_*/{MODEL_FILE}"))
        if not paths and args.baselines is None:
            print(f"evaluate.py: error: no trained model under {run_root}/seed_*/{MODEL_FILE}; "
                  "run `python train.py` first, pass --model, or pass --baselines",
                  file=sys.stderr)
            return 2
    try:
        env_kwargs = parse_env_kwargs(args.env_kwargs)
    except ValueError as exc:
        print(f"evaluate.py: error: {exc}", file=sys.stderr)
        return 2
    try:  # everything is loaded and checked before anything is written
        models = load_models(paths, args.env, env_kwargs)
    except ModelLoadError as exc:
        print(f"evaluate.py: error: {exc}", file=sys.stderr)
        return 2
    bench = Benchmark(env_id=args.env, n_episodes=args.episodes, env_kwargs=env_kwargs)
    out = run_benchmark(bench, models, args.baselines, seed=args.seed)
    out_dir = args.output or run_root / "eval"
    written = write_report(out, out_dir)
    print(markdown_table(out["report"]))
    for name, acc in out["report"].get("acceptance", {}).items():
        ok = acc["score_ok"] and acc["policy_map_ok"]
        print(f"acceptance {name}: {'PASS' if ok else 'FAIL'} ({acc})")
    print(f"wrote {', '.join(str(p) for p in written)} ({time.perf_counter() - start:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
