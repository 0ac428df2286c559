"""Checkpoints for an exact resume: :class:`ResumableCheckpointCallback`, and the training
state beside each checkpoint - the envs' internal state (:func:`capture_env_state`,
:func:`restore_env_state`), the rollout state and the RNGs (:func:`save_train_state`,
:func:`read_train_state`, :func:`restore_train_state`) - and :func:`latest_checkpoint`.
"""

from __future__ import annotations

import inspect
import json
import random
import zipfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from agents.runs.files import (
    CHECKPOINT_DIR,
    ModelLoadError,
    checkpoint_path,
    extra_state_path_for,
    latest_path,
    state_path_for,
    stats_path_for,
    symlink_error,
)
from agents.runs.loading import check_archive_sizes
from agents.runs.normalization import save_normalization
from slope_env.atomic import atomic_write, atomic_write_text

if TYPE_CHECKING:
    from agents.training.callbacks import HeldOutEvalCallback
    from agents.training.hooks import TrainingHooks

STATE_FORMAT = "slope_env.train_state/1"


class ResumableCheckpointCallback(BaseCallback):
    """Every ``save_freq`` steps, at a rollout boundary, everything a resume needs (as data)."""

    def __init__(self, run_dir: Path, save_freq: int, keep: int, evaluator: HeldOutEvalCallback,
                 last_saved: int | None = None, hooks: TrainingHooks | None = None):
        super().__init__()
        self.hooks = hooks  # the algorithm's extra state (``hooks.state_name``) is saved too
        self.run_dir = Path(run_dir)
        self.dir = self.run_dir / CHECKPOINT_DIR
        self.save_freq = save_freq
        self.keep = keep
        self.evaluator = evaluator
        self._last_saved = last_saved

    def save(self, model: Any = None) -> None:
        model = model if model is not None else self.model
        if self.dir.is_symlink():  # saving and pruning would write and delete elsewhere
            raise symlink_error(self.dir)
        steps = int(model.num_timesteps)
        model_path = checkpoint_path(self.run_dir, steps)
        atomic_write(model_path, model.save)
        normalizer = model.get_vec_normalize_env()
        if normalizer is not None:
            save_normalization(normalizer, stats_path_for(model_path), steps)
        save_train_state(model, state_path_for(model_path))
        name = self._state_name()
        if name is not None:
            atomic_write_text(extra_state_path_for(model_path, name),
                              json.dumps(self.hooks.state_dict()))
        history = [h for h in self.evaluator.history if h["timesteps"] <= steps]
        state = {"timesteps": steps, "model": model_path.name, "evaluations": history}
        # written last: a checkpoint exists once latest.json names it
        atomic_write_text(latest_path(self.run_dir), json.dumps(state))
        self._last_saved = steps
        self._prune()

    def _state_name(self) -> str | None:
        return None if self.hooks is None else self.hooks.state_name

    def _prune(self) -> None:
        ckpts = sorted(self.dir.glob("ckpt_*[0-9].zip"), key=lambda p: int(p.stem.split("_")[1]))
        name = self._state_name()
        for old in ckpts[: -self.keep]:
            extra = [] if name is None else [extra_state_path_for(old, name)]
            for path in (old, stats_path_for(old), state_path_for(old), *extra):
                path.unlink(missing_ok=True)

    def _on_rollout_start(self) -> None:
        if self._last_saved is None or self.num_timesteps - self._last_saved >= self.save_freq:
            self.save()

    def _on_step(self) -> bool:
        return True


# ---------------------------------------------------------------------------- resume state
_FOLLOW = ("venv", "env", "base", "envs")


def _env_chain(venv: Any) -> list[tuple[str, Any]]:
    """The objects a VecEnv is made of (wrappers, vector env, per-copy envs), with paths."""
    out: list[tuple[str, Any]] = []
    seen: set[int] = set()

    def visit(obj: Any, path: str) -> None:
        if obj is None or id(obj) in seen or not hasattr(obj, "__dict__"):
            return
        seen.add(id(obj))
        out.append((path, obj))
        for name in _FOLLOW:
            child = vars(obj).get(name)
            if name == "envs" and isinstance(child, list):
                for i, env in enumerate(child):
                    visit(env, f"{path}.envs[{i}]")
            elif child is not None and not isinstance(child, (list, dict)):
                visit(child, f"{path}.{name}")

    visit(venv, "venv")
    return out


def _plain(value: Any) -> Any:
    """A JSON-able copy of a scalar or a list/tuple of scalars; ``_SKIP`` otherwise."""
    if isinstance(value, np.generic):
        return value.item()
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, (list, tuple)):
        items = [_plain(v) for v in value]
        return _SKIP if any(v is _SKIP for v in items) else items
    return _SKIP


_SKIP = object()


def capture_env_state(venv: Any, chain: list[tuple[str, Any]] | None = None
                      ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The mutable state of every object ``venv`` is made of, as arrays and JSON values.

    Generic on purpose (the env package owns its internals): each object's numeric arrays,
    RNG states (``np.random.Generator``) and plain scalars / lists of scalars, one level
    deep (tuples and dicts of arrays included). Objects such as tables, models and spaces
    are configuration, rebuilt identically from ``config.yml``.
    """
    arrays: dict[str, np.ndarray] = {}
    values: dict[str, Any] = {}
    for path, obj in chain if chain is not None else _env_chain(venv):
        for name, value in vars(obj).items():
            key = f"{path}:{name}"
            if isinstance(value, np.ndarray) and value.dtype != object:
                arrays[key] = value.copy()
            elif isinstance(value, np.random.Generator):
                values[key] = {"generator": value.bit_generator.state}
            elif isinstance(value, list) and value and all(
                    v is None or isinstance(v, np.random.Generator) for v in value):
                # per-copy RNGs (the native vector env draws each copy's episodes from its own)
                values[key] = {"generators": [None if v is None else v.bit_generator.state
                                              for v in value]}
            elif isinstance(value, (tuple, list)) and value and all(
                    isinstance(v, np.ndarray) and v.dtype != object for v in value):
                for i, v in enumerate(value):
                    arrays[f"{key}[{i}]"] = v.copy()
            elif isinstance(value, dict) and value and all(
                    isinstance(v, np.ndarray) and v.dtype != object for v in value.values()):
                for k, v in value.items():
                    arrays[f"{key}{{{k}}}"] = v.copy()
            elif name not in _FOLLOW and (plain := _plain(value)) is not _SKIP:
                values[key] = {"value": plain}
    return arrays, values


def restore_env_state(venv: Any, arrays: dict[str, np.ndarray], values: dict[str, Any],
                      chain: list[tuple[str, Any]] | None = None) -> None:
    """Put a :func:`capture_env_state` snapshot back (in place where an array exists, so
    views into it stay views)."""
    objects = dict(chain if chain is not None else _env_chain(venv))
    groups: dict[str, dict[str, Any]] = {}
    for key, value in arrays.items():
        path, _, name = key.partition(":")
        groups.setdefault(path, {})[name] = value
    for key, value in values.items():
        path, _, name = key.partition(":")
        groups.setdefault(path, {})[name] = value
    missing = sorted(set(groups) - set(objects))
    if missing:
        raise ModelLoadError(f"the checkpoint's env state does not fit this env: {missing[:3]}")
    for path, entries in groups.items():
        obj = objects[path]
        for name, value in entries.items():
            attr = name.split("[")[0].split("{")[0]
            declared = getattr(type(obj), attr, None)
            unknown = attr not in vars(obj) and not hasattr(type(obj), attr)
            if (attr.startswith("__") or callable(declared) or isinstance(declared, property)
                    or (unknown and _reaches(obj, attr))):
                # data attributes only: a file cannot shadow a method or a property, nor a
                # name a wrapper forwards inwards (``wrapper.weight`` is the env's)
                raise ModelLoadError(f"the checkpoint's env state names {path}.{attr}, "
                                     "which is not a data attribute of this env")
            if attr in _settings(obj):
                _check_setting(path, obj, attr, name, value)
            if isinstance(value, dict) and "generator" in value:
                _restore_generator(obj, name, value["generator"])
            elif isinstance(value, dict) and "generators" in value:
                current = getattr(obj, name, None)
                states = list(value["generators"])
                if not isinstance(current, list) or len(current) != len(states):
                    current = [None] * len(states)
                    setattr(obj, name, current)
                for i, gen_state in enumerate(states):
                    if gen_state is None:
                        current[i] = None
                    else:
                        _restore_generator(current, i, gen_state)
            elif isinstance(value, dict) and "value" in value:
                current = getattr(obj, name, None)
                restored = value["value"]
                if not _same_kind(current, restored):
                    raise ModelLoadError(
                        f"the checkpoint's env state gives {path}.{name} the value "
                        f"{restored!r:.60}, which does not fit its "
                        f"{type(current).__name__} in this env")
                setattr(obj, name, tuple(restored) if isinstance(current, tuple) else restored)
            else:
                _restore_array(obj, name, value)
    _checks_done(objects.values())


def _checks_done(objects: Any) -> None:
    """Gymnasium's ``PassiveEnvChecker`` checks an env's first reset and steps once, keeping
    the reset's (obs, info) to compare (not data this snapshot holds). A restored env is
    mid-episode and was checked before the checkpoint: its checker is marked done, or its
    first step would compare against a reset that never happened here."""
    from gymnasium.wrappers import PassiveEnvChecker

    for obj in objects:
        if isinstance(obj, PassiveEnvChecker):
            obj.checked_reset = obj.checked_step = obj.checked_data_reuse = True
            obj._previous_data = None


def _same_kind(current: Any, restored: Any) -> bool:
    """Whether a JSON value can replace ``current`` (a number for a number, a list for a
    list or tuple, ...); None may replace anything and anything None."""
    if current is None or restored is None:
        return True
    if isinstance(current, (bool, np.bool_)):
        return isinstance(restored, bool)
    if isinstance(current, (int, float, np.number)):
        return isinstance(restored, (int, float)) and not isinstance(restored, bool)
    if isinstance(current, (list, tuple)):
        return isinstance(restored, list)
    return isinstance(restored, type(current))


def _reaches(obj: Any, attr: str) -> bool:
    """Whether ``obj.attr`` already means something (a name its ``__getattr__`` forwards
    to a wrapped env)."""
    try:
        getattr(obj, attr)
    except Exception:  # noqa: BLE001 - AttributeError, or a wrapper's own error
        return False
    return True


def _settings(obj: Any) -> set[str]:
    """The attributes that hold what ``obj`` was built with: its constructor's keywords,
    as named or with a leading underscore (``TimeLimit``'s ``_max_episode_steps``), and the
    copy count. They come from ``config.yml``, not from the state file."""
    try:
        params = inspect.signature(type(obj).__init__).parameters.values()
    except (TypeError, ValueError):
        params = []
    names = {p.name for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}
    names -= {"self", *_FOLLOW}
    return {"num_envs"} | names | {"_" + n for n in names}


def _check_setting(path: str, obj: Any, attr: str, name: str, value: Any) -> None:
    """A state entry may repeat a setting of the freshly built env, never change it."""
    current = getattr(obj, attr, _SKIP)
    if current is _SKIP:
        raise ModelLoadError(f"the checkpoint's env state sets {path}.{attr}, a setting the "
                             "env config.yml builds does not have; refusing to resume")
    if isinstance(value, dict) and "value" in value:
        same = _plain(current) == value["value"]
        shown = value["value"]
    elif isinstance(value, np.ndarray) and name == attr:
        same = isinstance(current, np.ndarray) and np.array_equal(current, value)
        shown = value.tolist() if value.size <= 8 else f"an array of shape {value.shape}"
    else:
        same, shown = False, type(value).__name__
    if not same:
        raise ModelLoadError(f"the checkpoint's env state sets {path}.{attr} = {shown!r}, but "
                             f"the env config.yml builds has {_plain(current)!r}; refusing "
                             "to resume with settings other than the run's")


_BIT_GENERATORS = ("PCG64", "PCG64DXSM", "MT19937", "Philox", "SFC64")


def _restore_generator(obj: Any, name: str | int, state: dict[str, Any]) -> None:
    """Set the generator ``obj.name`` (or ``obj[name]`` for a list) to ``state``."""
    generator = obj[name] if isinstance(name, int) else getattr(obj, name, None)
    if not isinstance(generator, np.random.Generator):  # not drawn from yet after the load
        kind = state.get("bit_generator") if isinstance(state, dict) else None
        if kind not in _BIT_GENERATORS:
            raise ModelLoadError(f"the checkpoint's env state has an unknown RNG {kind!r}")
        generator = np.random.Generator(getattr(np.random, kind)())
        if isinstance(name, int):
            obj[name] = generator
        else:
            setattr(obj, name, generator)
    generator.bit_generator.state = state


def _restore_array(obj: Any, name: str, value: np.ndarray) -> None:
    for sep, close in (("[", "]"), ("{", "}")):
        if name.endswith(close) and sep in name:
            attr, _, index = name[:-1].partition(sep)
            container = getattr(obj, attr, None)
            if container is None:  # not built yet after the load: rebuilt from the snapshot
                container = {} if sep == "{" else []
                setattr(obj, attr, container)
            if isinstance(container, list) and sep == "[" and int(index) == len(container):
                container.append(value.copy())
                return
            if sep == "{":  # dict keys were written with str(); find the key again
                index = next((k for k in container if str(k) == index), index)
            item = container[int(index)] if sep == "[" else container.get(index)
            if isinstance(item, np.ndarray):
                _check_fits(f"{attr}{sep}{index}{close}", item, value)
            if isinstance(item, np.ndarray) and item.shape == value.shape:
                item[...] = value
            elif isinstance(container, dict):
                container[index] = value.copy()
            elif isinstance(container, list):
                container[int(index)] = value.copy()
            else:  # a tuple of arrays of another shape: rebuild it
                items = list(container)
                items[int(index)] = value.copy()
                setattr(obj, attr, tuple(items))
            return
    current = getattr(obj, name, None)
    if isinstance(current, np.ndarray):
        _check_fits(name, current, value)
    elif current is not None:
        raise ModelLoadError(f"the checkpoint's env state holds an array for {name}, which is "
                             f"a {type(current).__name__} in this env")
    if (isinstance(current, np.ndarray) and current.shape == value.shape
            and current.dtype == value.dtype and current.flags.writeable):
        current[...] = value
    else:
        setattr(obj, name, value.copy())


def _check_fits(name: str, current: np.ndarray, value: np.ndarray) -> None:
    """An array put back must have the shape and the kind of dtype (float, int, bool) of
    the one it replaces: the envs' and buffers' arrays are allocated once, by the number of
    copies. An empty array is a placeholder (VecNormalize's ``old_reward``): anything fits."""
    if current.size == 0:
        return
    if current.shape != value.shape or current.dtype.kind != value.dtype.kind:
        raise ModelLoadError(f"the checkpoint's entry {name} is {value.dtype}{list(value.shape)}"
                             f", this env's is {current.dtype}{list(current.shape)}")


def _model_parts(model: Any) -> list[tuple[str, Any]]:
    """An off-policy model's own state holders: the replay buffer, and the action space whose
    RNG draws the random actions before ``learning_starts``."""
    return [("buffer", model.replay_buffer), ("action_space", model.action_space)]


_ROLLOUT_STATE = ("_last_obs", "_last_episode_starts", "_last_original_obs")


def read_extra_state(path: Path) -> dict[str, Any]:
    """Read an algorithm's ``ckpt_N_<name>.json`` (checked when its hooks load it)."""
    if not path.is_file():
        raise ModelLoadError(f"{path} is missing: this checkpoint needs it to resume exactly; "
                             "start over with --overwrite")
    try:
        state = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ModelLoadError(f"{path} is damaged ({exc}); cannot resume") from exc
    if not isinstance(state, dict):
        raise ModelLoadError(f"{path} is damaged: not a JSON object; cannot resume")
    return state


def save_train_state(model: Any, path: Path) -> Path:
    """Everything besides parameters the next rollout depends on, as a pickle-free npz."""
    import torch

    arrays, values = capture_env_state(model.get_env())
    out = {f"env/{k}": v for k, v in arrays.items()}
    buffer_values: dict[str, Any] = {}
    if getattr(model, "replay_buffer", None) is not None:  # off-policy: the buffer is state
        buffer_arrays, buffer_values = capture_env_state(None, _model_parts(model))
        out.update({f"buffer/{k}": v for k, v in buffer_arrays.items()})
    lstm = getattr(model, "_last_lstm_states", None)
    if lstm is not None:  # RecurrentPPO carries its LSTM state from rollout to rollout
        for part in ("pi", "vf"):
            for i, tensor in enumerate(getattr(lstm, part)):
                out[f"lstm/{part}/{i}"] = tensor.detach().cpu().numpy()
    for name in _ROLLOUT_STATE:
        value = getattr(model, name, None)
        if isinstance(value, np.ndarray):
            out[f"model/{name}"] = value
        elif value is not None:
            raise ModelLoadError(f"cannot checkpoint {name} of type {type(value).__name__}")
    out["rng/torch"] = torch.get_rng_state().numpy()
    # SB3 draws minibatch permutations from the legacy global RNG
    kind, keys, pos, has_gauss, cached = np.random.get_state()  # noqa: NPY002
    out["rng/numpy_keys"] = keys
    meta = {
        "format": STATE_FORMAT,
        "env_values": values,
        "buffer_values": buffer_values,
        "numpy": [kind, int(pos), int(has_gauss), float(cached)],
        "python": [random.getstate()[0], list(random.getstate()[1]), random.getstate()[2]],
        "ep_info_buffer": list(model.ep_info_buffer or []),
    }
    # a unicode array: no pickle needed (episode infos hold numpy scalars: plain numbers)
    out["meta"] = np.array(json.dumps(meta, default=lambda o: o.item()))

    def write(tmp: str) -> None:
        with open(tmp, "wb") as fh:
            np.savez(fh, **out)

    return atomic_write(path, write)


def _check_state_archive(path: Path) -> None:
    """The npz's member sizes within the model-zip limits, before numpy inflates any."""
    try:
        with zipfile.ZipFile(path) as archive:
            check_archive_sizes(path, archive)
    except (zipfile.BadZipFile, OSError, EOFError) as exc:
        raise ModelLoadError(f"{path} is damaged or not a training-state file: {exc}") from exc


def read_train_state(path: Path) -> dict[str, Any]:
    """Read and check a ``ckpt_N_state.npz`` (``allow_pickle=False``)."""
    if not path.is_file():
        raise ModelLoadError(
            f"{path} is missing: the checkpoint is incomplete (it keeps no rollout state); "
            "start over with --overwrite"
        )
    _check_state_archive(path)
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
        meta = json.loads(str(arrays.pop("meta")))
    except Exception as exc:  # zipfile/ValueError/KeyError: a damaged or foreign file
        raise ModelLoadError(f"{path} is damaged or not a training-state file: {exc}") from exc
    if not isinstance(meta, dict) or meta.get("format") != STATE_FORMAT:
        raise ModelLoadError(f"{path} is not a training-state file (format {STATE_FORMAT!r})")
    unknown = [k for k in arrays if k.startswith("model/") and k[6:] not in _ROLLOUT_STATE]
    if unknown:
        raise ModelLoadError(f"{path}: the checkpoint's state names an unknown model entry "
                             f"{unknown[0][6:]!r}")
    try:
        np_state = meta["numpy"]
        state = {
            "env_arrays": {k[4:]: v for k, v in arrays.items() if k.startswith("env/")},
            "env_values": dict(meta["env_values"]),
            "buffer_arrays": {k[7:]: v for k, v in arrays.items() if k.startswith("buffer/")},
            "buffer_values": dict(meta.get("buffer_values", {})),
            "lstm": {k[5:]: v for k, v in arrays.items() if k.startswith("lstm/")},
            "model": {k[6:]: v for k, v in arrays.items() if k.startswith("model/")},
            "torch": arrays["rng/torch"].astype(np.uint8),
            "numpy": (str(np_state[0]), arrays["rng/numpy_keys"].astype(np.uint32),
                      int(np_state[1]), int(np_state[2]), float(np_state[3])),
            "python": (int(meta["python"][0]), tuple(int(v) for v in meta["python"][1]),
                       meta["python"][2]),
            "ep_info_buffer": list(meta.get("ep_info_buffer", [])),
        }
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise ModelLoadError(f"{path} is damaged: {exc!r}") from exc
    return state


def restore_train_state(model: Any, state: dict[str, Any]) -> None:
    """Undo everything loading and seeding changed since the checkpoint (RNGs last)."""
    import torch

    restore_env_state(model.get_env(), state["env_arrays"], state["env_values"])
    if state["buffer_arrays"] or state["buffer_values"]:
        restore_env_state(None, state["buffer_arrays"], state["buffer_values"],
                          _model_parts(model))
    if state["lstm"]:
        from sb3_contrib.common.recurrent.type_aliases import RNNStates

        device = model.device
        parts = {p: tuple(torch.from_numpy(state["lstm"][f"{p}/{i}"].copy()).to(device)
                          for i in range(2)) for p in ("pi", "vf")}
        model._last_lstm_states = RNNStates(pi=parts["pi"], vf=parts["vf"])
    for name, value in state["model"].items():
        if name not in _ROLLOUT_STATE:
            raise ModelLoadError(f"the checkpoint's state names an unknown model entry {name!r}")
        current = getattr(model, name, None)
        if isinstance(current, np.ndarray):
            _check_fits(name, current, value)
        elif value.ndim < 1 or value.shape[0] != model.n_envs:
            raise ModelLoadError(f"the checkpoint's entry {name} has shape {list(value.shape)}"
                                 f", not one row per env copy ({model.n_envs})")
        setattr(model, name, value.copy())
    from collections import deque

    model.ep_info_buffer = deque(state["ep_info_buffer"], maxlen=model._stats_window_size)
    model.ep_success_buffer = deque(maxlen=model._stats_window_size)
    random.setstate(state["python"])
    np.random.set_state(state["numpy"])  # noqa: NPY002
    torch.set_rng_state(torch.from_numpy(state["torch"]))


def latest_checkpoint(run_dir: Path) -> dict[str, Any] | None:
    """The state saved with the newest checkpoint of ``run_dir`` (None if there is none)."""
    latest = latest_path(run_dir)
    if not latest.is_file():
        return None
    try:
        state = json.loads(latest.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ModelLoadError(f"{latest} is damaged ({exc}); cannot resume") from exc
    if (not isinstance(state, dict) or isinstance(state.get("timesteps"), bool)
            or not isinstance(state.get("timesteps"), int) or state["timesteps"] < 0
            or not isinstance(state.get("model"), str)
            or state["model"] != f"ckpt_{state['timesteps']}.zip"
            or not isinstance(state.get("evaluations"), list)
            or not all(isinstance(h, dict) and isinstance(h.get("timesteps"), int)
                       for h in state["evaluations"])):
        raise ModelLoadError(
            f"{latest} is damaged: expected {{'timesteps': N, 'model': 'ckpt_N.zip', "
            "'evaluations': [...]}; cannot resume"
        )
    state["model_path"] = checkpoint_path(run_dir, state["timesteps"])
    return state
