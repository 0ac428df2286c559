"""Loading trained agents and checkpoints as *data*: nothing in a model folder is unpickled.

A trained agent is a run folder written by :func:`agents.training.trainer.train`::

    model.zip           the SB3 model: parameters (read with ``torch.load(weights_only=True)``)
                        and a JSON ``data`` entry
    vecnormalize.json   observation/reward normalisation statistics as plain numbers
    config.yml          algorithm, env id, seed and the Zoo-format hyperparameters used

An SB3 zip's ``data`` entry stores every object JSON cannot hold (the policy class, the
spaces, schedules, ``policy_kwargs`` with an activation function...) as a base64 cloudpickle
under ``":serialized:"``; unpickling that runs whatever code the file's author put there.
:func:`load_model` therefore hands SB3 a ``custom_objects`` entry for *every* serialized key
(SB3's ``json_to_data`` then never decodes it) and rebuilds what those entries held from the
run's own ``config.yml`` (parsed with ``yaml.safe_load`` and the safe expression parser of
:mod:`agents.config.expressions`) and the env. A serialized key this loader does not know how to
rebuild is refused, not decoded. ``docs/security.md`` states the whole trust model.
"""

from __future__ import annotations

import json
import re
import warnings
import zipfile
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from agents.config.algorithms import DEFAULT_ALGO, algorithm_class
from agents.config.expressions import HyperparamsError
from agents.config.hyperparams import algorithm_kwargs, parse_hyperparams
from agents.environments import make_env
from agents.runs.files import CONFIG_FILE, MODEL_FILE, STATS_FILE, ModelLoadError, stats_path_for
from agents.runs.normalization import load_normalization
from agents.runs.run_config import RunConfig, find_run_config, read_run_config

# ------------------------------------------------------------------ archive limits
MAX_DATA_BYTES = 16 * 2**20
"""The largest ``data`` entry (JSON) an SB3 zip may inflate to: 16 MiB (a model's is KBs)."""
MAX_MEMBER_BYTES = 2**30
"""The largest any other member of a model zip or state npz may inflate to: 1 GiB."""
MAX_ARCHIVE_BYTES = 2 * 2**30
"""The most all members of one archive may inflate to together: 2 GiB."""
MAX_RATIO = 1000
"""The most a member above :data:`SMALL_MEMBER_BYTES` may inflate per stored byte."""
SMALL_MEMBER_BYTES = 16 * 2**20
MAX_MEMBERS = 4096


def check_archive_sizes(path: Path, archive: zipfile.ZipFile,
                        limits: dict[str, int] | None = None) -> None:
    """Refuse a zip bomb from its directory alone, before any member is inflated.

    Each member's declared size (``ZipInfo.file_size``) must be within ``limits[name]``
    (else :data:`MAX_MEMBER_BYTES`), all of them within :data:`MAX_ARCHIVE_BYTES`, and a
    member above :data:`SMALL_MEMBER_BYTES` may not inflate more than :data:`MAX_RATIO`
    times. ``zipfile`` stops a member's output at its declared size (a larger one then
    fails its CRC check), so these bound what reading the archive can cost.
    """
    infos = archive.infolist()
    if len(infos) > MAX_MEMBERS:
        raise ModelLoadError(f"{path} has {len(infos)} members, above the limit of "
                             f"{MAX_MEMBERS}; not read")
    total = 0
    for info in infos:
        limit = (limits or {}).get(info.filename, MAX_MEMBER_BYTES)
        size = info.file_size
        if size > limit:
            raise ModelLoadError(f"{path}: member {info.filename!r} inflates to {size} bytes, "
                                 f"above the limit of {limit} (a zip bomb?); not read")
        if size > SMALL_MEMBER_BYTES and size > MAX_RATIO * max(info.compress_size, 1):
            raise ModelLoadError(f"{path}: member {info.filename!r} inflates "
                                 f"{size / max(info.compress_size, 1):.0f}-fold to {size} "
                                 f"bytes, above the limit of {MAX_RATIO}-fold (a zip bomb?); "
                                 "not read")
        total += size
    if total > MAX_ARCHIVE_BYTES:
        raise ModelLoadError(f"{path}: its members inflate to {total} bytes together, above "
                             f"the limit of {MAX_ARCHIVE_BYTES} (a zip bomb?); not read")


# ------------------------------------------------------------------ the model file
def model_path(path: str | Path) -> Path:
    """The model file ``path`` names (a run folder: its ``model.zip``); it must exist."""
    path = Path(path)
    hint = "train one with `python train.py` or pass the path of an existing model.zip"
    if not path.exists():
        raise ModelLoadError(f"model file not found: {path} ({hint})")
    if path.is_dir():
        if (path / MODEL_FILE).is_file():
            return path / MODEL_FILE
        raise ModelLoadError(f"{path} is a folder without {MODEL_FILE} ({hint})")
    return path


def check_model_file(path: str | Path) -> Path:
    """Check that ``path`` is a complete stable-baselines3 zip; return it as a Path."""
    path = model_path(path)
    read_model_data(path)
    return path


def read_model_data(path: Path) -> dict[str, Any]:
    """The JSON ``data`` entry of an SB3 zip, after checking the archive is complete."""
    if not zipfile.is_zipfile(path):
        raise ModelLoadError(
            f"{path} is not a stable-baselines3 model: not a zip archive "
            "(truncated by an interrupted copy, or a different kind of file)"
        )
    try:
        with zipfile.ZipFile(path) as archive:
            # sizes first: SB3's own loader reads policy.pth & co. into memory whole
            check_archive_sizes(path, archive, {"data": MAX_DATA_BYTES})
            names = set(archive.namelist())
            bad = archive.testzip()
            data = archive.read("data") if "data" in names else None
    except (zipfile.BadZipFile, OSError, EOFError) as exc:
        raise ModelLoadError(f"{path} is a damaged zip archive (truncated?): {exc}") from exc
    if bad is not None:
        raise ModelLoadError(f"{path} is damaged: member {bad!r} fails its CRC check (truncated?)")
    if data is None or "policy.pth" not in names:
        # a truncated SB3 zip can still parse: as the inner policy.pth archive it ends with
        raise ModelLoadError(
            f"{path} is not a complete stable-baselines3 model (truncated, or a different kind "
            f"of zip): no 'data'/'policy.pth' entries, found {sorted(names)[:4]}"
        )
    try:
        meta = json.loads(data)
    except (ValueError, RecursionError) as exc:
        raise ModelLoadError(f"{path}: its 'data' entry is not SB3 JSON: {exc}") from exc
    if not isinstance(meta, dict) or "policy_class" not in meta:
        raise ModelLoadError(f"{path}: its 'data' entry has no policy_class (not an SB3 model)")
    return meta




_NUMBER = re.compile(r"[-+]?(?:inf|nan|\d+\.?\d*(?:e[-+]?\d+)?|\.\d+(?:e[-+]?\d+)?)")


def _check_saved_space(path: Path, what: str, saved: Any, expected: gym.Space) -> None:
    """Compare the JSON description SB3 keeps next to a serialized space with the env's."""
    if not isinstance(saved, dict):
        return
    fail = f"{path} was trained on a different env: its {what} space"
    kind = str(saved.get(":type:", ""))
    if kind and type(expected).__name__ not in kind:
        raise ModelLoadError(f"{fail} is a {kind}, the env's is {expected}")
    shape = saved.get("_shape")
    if shape is not None and str(shape).replace(" ", "") != str(list(expected.shape or ())
                                                                 ).replace(" ", ""):
        raise ModelLoadError(f"{fail} has shape {shape}, the env's is {expected}")
    if isinstance(expected, gym.spaces.Box):
        for bound in ("low", "high"):
            if not isinstance(saved.get(bound), str):
                continue
            values = np.array([float(v) for v in _NUMBER.findall(saved[bound])])
            ref = np.asarray(getattr(expected, bound), dtype=np.float64).ravel()
            if values.shape != ref.shape or not np.allclose(values, ref):
                raise ModelLoadError(f"{fail} has {bound} {saved[bound]}, the env's is "
                                     f"{getattr(expected, bound)}")


# state of an unfinished rollout and logging windows: rebuilt empty (a resume restores the
# rollout state from the checkpoint's arrays, agents.training.checkpoints.restore_train_state)
_REBUILT_EMPTY = ("_last_obs", "_last_episode_starts", "_last_original_obs", "ep_info_buffer",
                  "ep_success_buffer", "_last_lstm_states")


def rebuilt_objects(path: Path, data: dict[str, Any], config: RunConfig, algo_cls: type,
                    env: Any) -> dict[str, Any]:
    """``custom_objects`` for SB3's loader: every ``:serialized:`` entry, rebuilt as data.

    What the entries held is rebuilt the way training built it: the algorithm's class is
    constructed (without setting up a network) from the run's recorded policy name and
    hyperparameters on ``env``, and each entry is taken from that object - so the policy
    class, ``policy_kwargs`` with whatever the algorithm adds (A2C's RMSprop, SAC's
    ``use_sde``), the spaces, schedules, ``train_freq``, action noise are the run's own.
    SB3 substitutes these without decoding the pickles (``save_util.json_to_data``).
    """
    from stable_baselines3.common.utils import FloatSchedule

    hp = config.hyperparams
    aliases = getattr(algo_cls, "policy_aliases", {})
    if hp.policy not in aliases:
        raise ModelLoadError(f"{path}: policy {hp.policy!r} is not one of {config.algo}'s "
                             f"policies ({', '.join(sorted(aliases))})")
    try:
        with warnings.catch_warnings():  # e.g. PPO's batch-size advice for one eval env:
            warnings.simplefilter("ignore")  # the prototype is never trained
            proto = algo_cls(hp.policy, env, device="cpu", _init_setup_model=False,
                             **algorithm_kwargs(hp, env.action_space))
    except Exception as exc:  # a config that does not fit this algorithm or env
        raise ModelLoadError(f"{path}: the configuration in {config.path} does not make a "
                             f"{config.algo} model for this env: {exc}") from exc
    rebuilt = dict(vars(proto))
    rebuilt.update({name: None for name in _REBUILT_EMPTY})
    rebuilt["lr_schedule"] = FloatSchedule(proto.learning_rate)
    if rebuilt.get("target_entropy") == "auto":  # what SAC/TQC's _setup_model makes of it
        rebuilt["target_entropy"] = -np.prod(proto.action_space.shape).astype(np.float32)
    _check_plain_values(path, data, rebuilt)
    custom: dict[str, Any] = {}
    for key, value in data.items():
        serialized = isinstance(value, dict) and ":serialized:" in value
        if key in rebuilt and (serialized or key in ("policy_class", "policy_kwargs",
                                                     "observation_space", "action_space")):
            custom[key] = rebuilt[key]
        elif serialized:
            raise ModelLoadError(
                f"{path}: its 'data' entry {key!r} is a pickled Python object that this loader "
                "does not rebuild from the run's configuration; it was not decoded and the "
                "model is not loaded (a file written by this project never has one)"
            )
    return custom


def _plain_kind(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float, np.number)):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, dict):
        return "an object"
    if isinstance(value, (list, tuple)):
        return "a list"
    return type(value).__name__


def _check_plain_values(path: Path, data: dict[str, Any], rebuilt: dict[str, Any]) -> None:
    """The zip's plain JSON values (SB3 sets them on the model as they are) must have the
    kind the algorithm's own attribute has: a number for ``n_steps`` or ``num_timesteps``,
    a boolean for ``use_sde``...; where the attribute is None, null or a number (a string
    for ``tensorboard_log``). A value of another kind would fail in the middle of a run."""
    for key, value in data.items():
        if key not in rebuilt or (isinstance(value, dict) and ":serialized:" in value):
            continue
        expected = rebuilt[key]
        if expected is None:
            allowed = {"null", "a string"} if key.endswith("_log") else {"null", "a number"}
        elif isinstance(expected, (bool, int, float, str, dict, list, tuple, np.number)):
            allowed = {_plain_kind(expected)}
            if isinstance(expected, float) and not isinstance(expected, bool):
                allowed = {"a number"}
        else:
            continue  # an object (a schedule, a space): rebuilt from the config, not read
        if _plain_kind(value) not in allowed:
            raise ModelLoadError(f"{path}: its 'data' entry {key!r} is {_plain_kind(value)} "
                                 f"({value!r:.40}), expected {' or '.join(sorted(allowed))} "
                                 "(a damaged or foreign file)")
        if (key in ("num_timesteps", "_total_timesteps", "_num_timesteps_at_start", "n_envs")
                and (not isinstance(value, int) or value < 0)):
            raise ModelLoadError(f"{path}: its 'data' entry {key!r} is {value!r}, expected an "
                                 "integer >= 0 (a damaged or foreign file)")


def _check_sb3_reads_tensors_only() -> None:
    """SB3 reads ``policy.pth`` & co. with ``torch.load``; refuse a version without
    ``weights_only=True`` there (it would unpickle them). Checked in its source, once."""
    import inspect

    from stable_baselines3.common import save_util

    if "weights_only=True" not in inspect.getsource(save_util.load_from_zip_file):
        import stable_baselines3

        raise ModelLoadError(
            f"stable-baselines3 {stable_baselines3.__version__} loads parameters without "
            "torch.load(weights_only=True), i.e. by unpickling; upgrade it "
            "(pip install -U stable-baselines3; tested with 2.9)"
        )


def load_model(path: str | Path, config: RunConfig, env: Any = None, device: str = "cpu"
               ) -> Any:
    """Load an SB3 zip as data (see the module docstring) for ``env`` (an Env or VecEnv).

    ``env`` None: spaces from ``gymnasium.make(config.env_id)``; the model only predicts.
    """
    path = model_path(path)
    return _load_model(path, read_model_data(path), config, env, device)


def _load_model(path: Path, data: dict[str, Any], config: RunConfig, env: Any, device: str
                ) -> Any:
    """:func:`load_model` of a model whose ``data`` entry has been read and checked."""
    _check_sb3_reads_tensors_only()
    algo_cls = algorithm_class(config.algo)
    probe = env if env is not None else make_env(config.env_id, {})
    try:
        obs_space, act_space = probe.observation_space, probe.action_space
        if hasattr(probe, "num_envs") and hasattr(probe, "single_observation_space"):
            obs_space, act_space = probe.single_observation_space, probe.single_action_space
        _check_saved_space(path, "observation", data.get("observation_space"), obs_space)
        _check_saved_space(path, "action", data.get("action_space"), act_space)
        custom = rebuilt_objects(path, data, config, algo_cls, probe)
    finally:
        if env is None:
            probe.close()
    # SB3 builds the model on the zip's own plain-JSON "env" entry when no env is given, and
    # gymnasium.make("pkg.mod:Env") imports pkg.mod: the env comes from the caller (or the
    # run's validated config.yml id, above), never from the file.
    custom["env"] = None
    try:
        return algo_cls.load(path, env=env, device=device, custom_objects=custom)
    except Exception as exc:  # shape mismatches, a foreign state dict, ...
        raise ModelLoadError(
            f"{path} could not be loaded as a {config.algo} model with the configuration in "
            f"{config.path}: {exc}"
        ) from exc


class TrainedAgent:
    """A trained SB3 model plus the observation normalisation it was trained with.

    ``predict`` takes *raw* env observations (as the baselines do) and normalises them.
    ``obs_normalizer`` is a :class:`NormalizationStats` or a live ``VecNormalize``.
    """

    def __init__(self, model: Any, obs_normalizer: Any = None, name: str = DEFAULT_ALGO,
                 algo: str = DEFAULT_ALGO):
        self.model = model
        self.obs_normalizer = obs_normalizer
        self.name = name
        self.algo = algo

    def normalize(self, observation: np.ndarray) -> np.ndarray:
        if self.obs_normalizer is None:
            return np.asarray(observation, dtype=np.float32)
        return self.obs_normalizer.normalize_obs(np.asarray(observation, dtype=np.float32))

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        return self.model.predict(
            self.normalize(observation), state, episode_start, deterministic=deterministic
        )


def load_trained_agent(
    path: str | Path,
    env: gym.Env | None = None,
    name: str = DEFAULT_ALGO,
    device: str = "cpu",
    no_normalization: bool = False,
    algo: str = DEFAULT_ALGO,
) -> TrainedAgent:
    """Load ``model.zip`` with its ``config.yml`` and ``vecnormalize.json`` for ``env``.

    Reads only; writes nothing; unpickles nothing. Raises :class:`ModelLoadError` for a
    missing, truncated, foreign or unsafe file, a model whose spaces do not match ``env``,
    or statistics that are missing. ``no_normalization=True`` (``evaluate.py
    --no-normalization``) states that a model with neither ``config.yml`` nor statistics
    beside it (an SB3 zip trained elsewhere, as ``algo``) was trained without
    normalisation; a ``config.yml`` that records normalisation always wins.
    """
    path = model_path(path)
    data = read_model_data(path)  # the one read of the zip before SB3's own
    config_path = find_run_config(path)
    if config_path is not None:
        config = read_run_config(config_path)
    elif no_normalization:
        config = _bare_model_config(path, data, env, algo)
    else:
        raise ModelLoadError(
            f"{path} has no {CONFIG_FILE} beside it: the loader rebuilds the policy from the "
            "run's recorded algorithm, policy and hyperparameters instead of unpickling them "
            "from the zip, and the config says whether normalisation statistics belong to it. "
            f"Copy the whole run folder (model.zip, {CONFIG_FILE}, {STATS_FILE}); for an SB3 "
            "zip trained elsewhere without normalisation, pass --no-normalization"
        )
    model = _load_model(path, data, config, env, device)
    stats_path = stats_path_for(path)
    normalizer = None
    if stats_path.exists():
        normalizer = load_normalization(stats_path, model.observation_space)
        if normalizer.timesteps is not None and normalizer.timesteps != model.num_timesteps:
            # two files cannot be replaced in one atomic step: a kill between them shows here
            raise ModelLoadError(
                f"{stats_path} belongs to step {normalizer.timesteps} but {path.name} to step "
                f"{model.num_timesteps} (a training killed while saving?); run "
                "`python train.py --resume` with the run's --env/--seed/--output to finish it"
            )
    elif config.normalize:
        raise ModelLoadError(
            f"{path} was trained with normalisation ({config_path} says normalize) but "
            f"{stats_path.name} is missing beside it: copy it from the run folder; "
            "un-normalised observations would score a different policy"
        )
    return TrainedAgent(model, normalizer, name=name, algo=config.algo)


def _bare_model_config(path: Path, data: dict[str, Any], env: gym.Env | None, algo: str
                       ) -> RunConfig:
    """A config for an SB3 zip without ``config.yml`` (``--no-normalization``): its plain
    ``policy_kwargs`` JSON, ``MlpPolicy``, the given algorithm, the env it is scored on."""
    spec = getattr(env, "spec", None)
    if env is None or spec is None:
        raise ModelLoadError(f"{path}: a model without {CONFIG_FILE} needs the env it runs on")
    policy_kwargs = data.get("policy_kwargs", {})
    if not isinstance(policy_kwargs, dict) or ":serialized:" in policy_kwargs:
        raise ModelLoadError(
            f"{path}: its policy_kwargs are a pickled object (an activation function or a "
            f"class); they are not decoded. Put a {CONFIG_FILE} beside it that records them "
            "(algo, env_id, hyperparams with policy and policy_kwargs)"
        )
    policy_kwargs = {k: v for k, v in policy_kwargs.items() if k != "device"}
    raw = {"policy": "MlpPolicy", "normalize": False, "policy_kwargs": policy_kwargs}
    try:
        hp = parse_hyperparams(spec.id, raw, algo=algo)
    except HyperparamsError as exc:
        raise ModelLoadError(f"{path}: {exc}") from exc
    return RunConfig(path=None, algo=hp.algo, env_id=spec.id, hyperparams=hp, raw={})
