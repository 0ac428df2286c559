"""Agents for the SlopeTraction benchmark: training, loading and scoring controllers.

The public API:

* :class:`TrainConfig`, :func:`train` - train one registered algorithm into a run folder
  (``python train.py`` builds its flags from ``TrainConfig``'s fields);
* :func:`load_trained_agent` - a run folder's model, read as data, with the normalisation
  it was trained with;
* :class:`FunctionAgent` - a controller written as a plain function of the observations;
* :class:`Benchmark`, :func:`run_benchmark` - any controllers scored against the analytical
  optimum on one task (``python evaluate.py``).

The benchmark matrix, algorithms × tasks × seeds on Ray Tune (``python benchmark.py``, the
``bench`` extra), is :mod:`agents.sweep`.

The rooms: ``config/`` (the algorithm registry, Zoo-format hyperparameters), ``controllers/``
(baselines, FunctionAgent), ``runs/`` (run-folder files, lock, loading), ``training/``,
``evaluation/`` (rollouts, suite, policy map, statistics, report), ``sweep/`` (the matrix,
its ledger, the leaderboard), ``environments.py`` (env construction, seed ranges) and
``datasets.py`` (Minari datasets); docs/architecture.md maps them.
"""

from agents.controllers.custom import FunctionAgent as FunctionAgent
from agents.evaluation.report import Benchmark as Benchmark
from agents.evaluation.report import run_benchmark as run_benchmark
from agents.runs.loading import load_trained_agent as load_trained_agent
from agents.training.train_config import TrainConfig as TrainConfig
from agents.training.trainer import train as train
