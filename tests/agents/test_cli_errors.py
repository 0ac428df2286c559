"""Bad command-line input: one line on stderr naming the flag, exit code 2, no traceback,
nothing written (each CLI's ``main`` run in-process)."""

from __future__ import annotations

from pathlib import Path

import pytest

import agents.datasets as datasets
import benchmark
import evaluate
import train
from agents.sweep.matrix import Matrix

CLIS = {"train": train, "evaluate": evaluate, "benchmark": benchmark, "datasets": datasets}
PREFIX = {"datasets": "python -m agents.datasets"}

CASES = [
    ("train", "--env", ["--env", "foo.bar:Baz-v0", "--hyperparams", "{cp}"]),
    ("train", "--env", ["--env", "NoSuchEnv-v0"]),
    ("train", "--env-kwargs", ["--env-kwargs", "nosuch=1"]),
    ("train", "--env-kwargs", ["--env-kwargs", "slope=[1,"]),
    ("train", "--eval-episodes", ["--eval-episodes", "0"]),
    ("train", "--device", ["--device", "bogus"]),
    ("train", "--env", ["--env", "CartPole-v1"]),
    ("train", "--env", ["--env", "CartPole-v1", "--hyperparams", "{cp}"]),
    ("train", "--output", ["--output", "{file}"]),
    ("train", "--output", ["--output", "{file}/runs"]),
    ("train", "--eval-freq", ["--eval-freq", "0"]),
    ("train", "--eval-freq", ["--eval-freq", "-1"]),
    ("train", "--checkpoint-freq", ["--checkpoint-freq", "0"]),
    ("train", "--timesteps", ["--timesteps", "0"]),
    ("evaluate", "--env-kwargs", ["--baselines", "random", "--env-kwargs", "slope=[1,"]),
    ("evaluate", "--env", ["--baselines", "random", "--env", "CartPole-v1"]),
    ("evaluate", "--env", ["--baselines", "random", "--env", "this:SlopeTraction-v0"]),
    ("benchmark", "--output", ["--quick", "--output", "{file}"]),
    ("benchmark", "--timesteps", ["--quick", "--timesteps", "-5"]),
    ("benchmark", "--seeds", ["--quick", "--seeds", "-1"]),
    ("benchmark", "--episodes", ["--quick", "--episodes", "0"]),
    ("benchmark", "--tasks", ["--quick", "--tasks", "NoSuchEnv-v0"]),
    ("benchmark", "--num-cpus", ["--quick", "--num-cpus", "0"]),
    ("train", "--n-envs", ["--n-envs", "0"]),
    ("train", "--keep-checkpoints", ["--keep-checkpoints", "0"]),
    ("train", "--threads", ["--threads", "0"]),
    ("train", "--seed", ["--seed", "-1"]),
    ("train", "--env-kwargs", ["--env-kwargs", "model=TractionModel"]),
    ("train", "--env-kwargs", ["--env-kwargs", "a=1", "a=2"]),
    # a keyword that changes the observation space makes another task: refused before any
    # training (held-out evaluation runs the env as registered, where the policy cannot act)
    ("train", "--env-kwargs", ["--env", "SlopeTractionAnticipation-v2",
                               "--env-kwargs", "preview_distances=[25,50]"]),
    ("evaluate", "--episodes", ["--baselines", "random", "--episodes", "0"]),
    ("evaluate", "--output", ["--baselines", "random", "--output", "{file}/eval"]),
    ("datasets", "--env-kwargs", ["--dataset-id", "slope_env/t/x-v0", "--env-kwargs", "foo=1"]),
    ("datasets", "--env", ["--dataset-id", "slope_env/t/x-v0", "--env", "this:X-v0"]),
    ("datasets", "--episodes", ["--dataset-id", "slope_env/t/x-v0", "--episodes", "0"]),
]


@pytest.mark.parametrize(("cli", "flag", "argv"), CASES,
                         ids=[f"{c}-{' '.join(a)}" for c, _, a in CASES])
def test_bad_input_is_one_line_naming_the_flag(cli, flag, argv, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)  # a default output folder would land here
    (tmp_path / "a_file").write_text("not a folder\n")
    cp = tmp_path / "cp.yml"
    cp.write_text("CartPole-v1:\n  n_envs: 1\n  n_timesteps: 64\n  policy: MlpPolicy\n"
                  "foo.bar:Baz-v0:\n  n_envs: 1\n  n_timesteps: 64\n  policy: MlpPolicy\n")
    argv = [a.format(file=tmp_path / "a_file", cp=cp) for a in argv]
    out = tmp_path / "out"
    if "--output" not in argv and cli != "datasets":
        argv += ["--output", str(out)]
    if cli == "datasets":
        monkeypatch.setenv("MINARI_DATASETS_PATH", str(out))
    if cli == "train":
        argv += ["--no-progress", "--no-tensorboard"]

    def no_training(*args, **kwargs):
        raise AssertionError("training started: the input was accepted")

    monkeypatch.setattr("agents.training.trainer._train_locked", no_training)
    before = sorted(p.name for p in tmp_path.iterdir())
    assert CLIS[cli].main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and "\n" not in err, err
    assert err.startswith(f"{PREFIX.get(cli, cli + '.py')}: error: {flag}"), err
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written


def test_default_algorithms_skip_those_without_the_task():
    """``--tasks SlopeTraction-v0`` without ``--algos``: PPO-Lagrangian has no task there."""
    m = Matrix.build(tasks=["SlopeTraction-v0"])
    assert "ppo_lagrangian" not in m.algorithms and "ppo" in m.algorithms
    assert "ppo_lagrangian" in Matrix.build(tasks=["SlopeTractionStable-v1"]).algorithms
    with pytest.raises(ValueError, match="run on none of the tasks"):
        Matrix.build(algorithms=["ppo_lagrangian"], tasks=["SlopeTraction-v0"])


def test_the_matrix_refuses_bad_budgets_and_seeds():
    with pytest.raises(ValueError, match="timesteps must be >= 1"):
        Matrix.build(timesteps=-5, quick=True)
    with pytest.raises(ValueError, match="seeds must be >= 0"):
        Matrix.build(seeds=[-1], quick=True)


def test_help_states_the_frequencies_are_at_least_one(capsys):
    with pytest.raises(SystemExit):
        train.main(["--help"])
    text = capsys.readouterr().out
    assert "--eval-freq" in text and "only the final evaluation" in text
    assert Path(train.__file__).name == "train.py"


TINY_SLOPE = """\
SlopeTraction-v0:
  n_envs: 2
  n_timesteps: 256
  policy: 'MlpPolicy'
  normalize: true
  n_steps: 64
  batch_size: 64
  n_epochs: 1
  policy_kwargs: "dict(net_arch=[8])"
"""


def test_quick_evaluation_of_two_seeds(tmp_path, monkeypatch, capsys):
    """``--timesteps 200`` trains whole rollouts (256 steps) and config.yml records both;
    evaluate.py's default folder follows the algorithm, it draws every learner's policy
    map, and its --quick report says it is a smoke test, with no interval from 2 runs and
    the versions and commit recorded."""
    import json

    import yaml

    monkeypatch.chdir(tmp_path)
    hp = tmp_path / "hp.yml"
    hp.write_text(TINY_SLOPE)
    assert train.main(["--hyperparams", str(hp), "--seed", "0", "1", "--timesteps", "200",
                       "--eval-freq", "128", "--eval-episodes", "1", "--no-progress",
                       "--no-tensorboard"]) == 0
    record = yaml.safe_load(Path("runs/ppo/SlopeTraction-v0/seed_0/config.yml").read_text())
    assert record["n_timesteps"] == 200 and record["trained_timesteps"] == 256
    assert evaluate.main(["--quick", "--episodes", "2", "--baselines", "paper_rule"]) == 0
    out = Path("runs/ppo/SlopeTraction-v0/eval")
    maps = sorted(p.name for p in out.glob("policy_map_*.png"))
    assert maps == ["policy_map_greedy_oracle.png", "policy_map_ppo_seed_0.png",
                    "policy_map_ppo_seed_1.png"]
    report = json.loads((out / "report.json").read_text())
    assert report["smoke_test"] is True and report["policy_map_grid"]["n_slopes"] == 5
    assert report["provenance"]["versions"]["slope_env"]
    assert report["aggregate"]["ppo"]["iqm_ci95"] is None
    text = (out / "report.md").read_text()
    assert "Smoke test — not for citation" in text and "n/a (n<3)" in text
    capsys.readouterr()
    # baselines only: not under any algorithm's folder
    assert evaluate.main(["--quick", "--episodes", "1", "--baselines", "paper_rule",
                          "--model"]) == 0
    assert (Path("runs/eval/SlopeTraction-v0") / "report.json").is_file()


def test_an_entry_sb3_cannot_build_leaves_no_folder(tmp_path, capsys):
    """The model is built before config.yml is written: a hyperparameter value SB3 refuses
    is one line naming the file, and the run folder this call created is gone again."""
    hp = tmp_path / "hp.yml"
    hp.write_text(TINY_SLOPE.replace("batch_size: 64", "batch_size: 1"))
    out = tmp_path / "out"
    assert train.main(["--hyperparams", str(hp), "--output", str(out), "--no-progress",
                       "--no-tensorboard"]) == 2
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and "\n" not in err, err
    assert err.startswith(f"train.py: error: {hp}: the SlopeTraction-v0 entry does not build")
    assert not out.exists()


def test_an_id_without_a_fitted_rule_is_one_line(tmp_path, capsys, monkeypatch):
    """An id the rules file has no entry for (a task registered before its rule was
    fitted): evaluate.py says so in one line, naming the command that fits one, before any
    episode (it used to end in a traceback from inside the benchmark)."""
    from agents.controllers import fitted_rule

    monkeypatch.chdir(tmp_path)
    rules = tmp_path / "rules.yml"
    rules.write_text(f"format: {fitted_rule.FORMAT}\nrules: {{}}\n")
    monkeypatch.setattr(fitted_rule.load_rule, "__defaults__", (rules,))
    code = evaluate.main(["--env", "SlopeTraction-v0", "--baselines", "paper_rule",
                          "fitted_rule", "--output", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert "Traceback" not in err and "\n" not in err, err
    assert err.startswith("evaluate.py: error: --env SlopeTraction-v0: "), err
    assert "python -m agents.controllers.fit_rule --env SlopeTraction-v0" in err
    assert not (tmp_path / "out").exists()
