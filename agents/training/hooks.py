"""What an algorithm adds to training, as one object (:class:`TrainingHooks`).

The registry (:mod:`agents.config.algorithms`) names each algorithm's hooks class;
:func:`agents.training.trainer.train` builds one per run and asks it, with no branch on the
algorithm, for

* ``info_keys`` - the per-copy ``info`` entries the training env must build, and
  :meth:`~TrainingHooks.wrap_env` - a VecEnv wrapper applied before ``VecNormalize``;
* :meth:`~TrainingHooks.callbacks` - SB3 callbacks added after the checkpointer;
* ``state_name``, :meth:`~TrainingHooks.state_dict`, :meth:`~TrainingHooks.load_state_dict` -
  extra state saved as JSON beside each checkpoint (``ckpt_N_<state_name>.json``) and
  restored on resume;
* :meth:`~TrainingHooks.record` - entries added to the run's ``config.yml``;
* :meth:`~TrainingHooks.evaluation_entries` - entries added to each held-out evaluation;
* :meth:`~TrainingHooks.budget_callback` - the benchmark suite at each env-step budget
  (:class:`~agents.training.callbacks.BudgetEvalCallback`, the same for every algorithm;
  its entries get :meth:`~TrainingHooks.evaluation_entries` too).

The base class adds nothing but the budget evaluations a run asks for: plain SB3 training.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnv

from agents.config.hyperparams import Hyperparams
from agents.training.callbacks import BudgetEvalCallback


class TrainingHooks:
    """No extra env wrapper, callback, checkpoint state or record; the budget evaluations.

    Parameters
    ----------
    env_id : str
        The training env's id.
    env_kwargs : dict
        The training env's keywords (its training distribution).
    hyperparams : Hyperparams
        The run's hyperparameters (:attr:`Hyperparams.extra` holds the algorithm's own keys).
    """

    #: per-copy ``info`` entries the training env must report
    info_keys: tuple[str, ...] = ()
    #: name of the extra checkpoint state (``ckpt_N_<state_name>.json``); None: none
    state_name: str | None = None

    def __init__(self, env_id: str, env_kwargs: dict[str, Any], hyperparams: Hyperparams):
        self.env_id = env_id
        self.env_kwargs = env_kwargs
        self.hyperparams = hyperparams

    def wrap_env(self, venv: VecEnv) -> VecEnv:
        """The training VecEnv, wrapped before ``VecNormalize``."""
        return venv

    def callbacks(self, venv: VecEnv) -> list[BaseCallback]:
        """SB3 callbacks of the run on ``venv`` (the training env as built)."""
        return []

    def state_dict(self) -> dict[str, Any]:
        """The extra checkpoint state, as JSON values."""
        return {}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore :meth:`state_dict`; a damaged state is a ``ValueError``."""

    def record(self) -> dict[str, Any]:
        """Entries of the run's ``config.yml``."""
        return {}

    def evaluation_entries(self) -> dict[str, Any]:
        """Entries added to each held-out evaluation (``evaluations.json``)."""
        return {}

    def budget_callback(self, run_dir: Path, algo: str, budgets: Sequence[int],
                        n_episodes: int, evaluations: list[dict[str, Any]] | None = None
                        ) -> BudgetEvalCallback | None:
        """The run's evaluations on the benchmark suite at ``budgets`` (those within the
        run's ``n_timesteps``), ``evaluations`` those a resumed run keeps; None: no budget."""
        within = [b for b in budgets if b <= self.hyperparams.n_timesteps]
        if not within:
            return None
        return BudgetEvalCallback(run_dir, self.env_id, within, n_episodes, algo=algo,
                                  evaluations=evaluations, extras=self.evaluation_entries)
