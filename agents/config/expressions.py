"""The safe parser of Zoo-format expressions: literals, ``dict(...)`` and whitelisted names.

RL Baselines3 Zoo writes some values as Python expressions (``policy_kwargs: "dict(
net_arch=[64, 64], activation_fn=nn.ReLU)"``). They are parsed here with :mod:`ast` and
converted node by node; nothing is evaluated (docs/security.md).
"""

from __future__ import annotations

import ast
from typing import Any


class HyperparamsError(ValueError):
    """A hyperparameter file is missing, malformed, or lacks the requested env id."""


# ------------------------------------------------------------------ the safe parser
def _allowed_names() -> dict[str, Any]:
    import torch
    import torch.nn as nn

    activations = ("ReLU", "Tanh", "ELU", "LeakyReLU", "GELU", "SiLU", "Sigmoid", "Softplus",
                   "Mish", "SELU", "CELU", "Identity")
    optimizers = ("Adam", "AdamW", "SGD", "RMSprop", "Adamax", "NAdam", "RAdam", "Adagrad")
    names: dict[str, Any] = {}
    for prefix in ("nn", "th.nn", "torch.nn"):
        names.update({f"{prefix}.{a}": getattr(nn, a) for a in activations})
    for prefix in ("th.optim", "torch.optim", "optim"):
        names.update({f"{prefix}.{o}": getattr(torch.optim, o) for o in optimizers})
    from stable_baselines3.common.sb2_compat.rmsprop_tf_like import RMSpropTFLike

    names["RMSpropTFLike"] = RMSpropTFLike  # the Zoo's Atari A2C optimiser
    names.update({"True": True, "False": False, "None": None})
    return names


#: Dotted names an expression may use (built on first use: torch imports slowly).
ALLOWED_NAMES: dict[str, Any] = {}


def _dotted(node: ast.AST) -> str | None:
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if not isinstance(node, ast.Name):
        return None
    parts.append(node.id)
    return ".".join(reversed(parts))


def _convert(node: ast.AST, key: str, text: str) -> Any:
    def refuse(what: str) -> HyperparamsError:
        return HyperparamsError(
            f"{key}: {what} in {_shown(text)} is not allowed; a hyperparameter expression may hold "
            "only literals, dict(...), lists, tuples, {...} and the names "
            "nn.<activation>, th.optim.<optimiser> (agents.config.expressions.ALLOWED_NAMES)"
        )

    if isinstance(node, ast.Constant):
        if isinstance(node.value, (int, float, str, bool)) or node.value is None:
            return node.value
        raise refuse(f"the constant {node.value!r}")
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        value = _convert(node.operand, key, text)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise refuse(f"'{ast.unparse(node)}'")
        return -value if isinstance(node.op, ast.USub) else value
    if isinstance(node, ast.List):
        return [_convert(e, key, text) for e in node.elts]
    if isinstance(node, ast.Tuple):
        return tuple(_convert(e, key, text) for e in node.elts)
    if isinstance(node, ast.Dict):
        if any(k is None for k in node.keys):
            raise refuse("'**' unpacking")
        keys = [_convert(k, key, text) for k in node.keys]
        if not all(isinstance(k, (str, int, float)) for k in keys):
            raise refuse("a non-literal dict key")
        return dict(zip(keys, (_convert(v, key, text) for v in node.values), strict=True))
    if isinstance(node, ast.Call):
        if not (isinstance(node.func, ast.Name) and node.func.id == "dict"):
            raise refuse(f"the call '{ast.unparse(node.func)}(...)'")
        if node.args or any(kw.arg is None for kw in node.keywords):
            raise refuse("dict(...) with positional or '**' arguments")
        return {kw.arg: _convert(kw.value, key, text) for kw in node.keywords}
    if isinstance(node, (ast.Name, ast.Attribute)):
        name = _dotted(node)
        if not ALLOWED_NAMES:
            ALLOWED_NAMES.update(_allowed_names())
        if name is None or name not in ALLOWED_NAMES:
            raise refuse(f"the name '{ast.unparse(node)}'")
        return ALLOWED_NAMES[name]
    raise refuse(f"'{ast.unparse(node)}'")


#: The longest expression parsed (a Zoo ``policy_kwargs`` string is ~100 characters).
MAX_EXPRESSION_CHARS = 10_000


def _shown(text: str, limit: int = 80) -> str:
    """``text`` for an error message: repr'd, cut to ``limit`` characters."""
    return repr(text) if len(text) <= limit else repr(text[:limit]) + f"... ({len(text)} chars)"


def parse_expression(text: str, key: str) -> Any:
    """Parse one Zoo-style expression string into data, without evaluating anything.

    >>> parse_expression("dict(net_arch=dict(pi=[64], vf=[64]), log_std_init=-2)", "k")
    {'net_arch': {'pi': [64], 'vf': [64]}, 'log_std_init': -2}

    Longer than :data:`MAX_EXPRESSION_CHARS`, or nested beyond what the parser's stack
    holds (``MemoryError`` / ``RecursionError`` in :mod:`ast`): a :class:`HyperparamsError`.
    """
    text = str(text)
    if len(text) > MAX_EXPRESSION_CHARS:
        raise HyperparamsError(f"{key}: {_shown(text)} is longer than {MAX_EXPRESSION_CHARS} "
                               "characters; not parsed")
    try:
        tree = ast.parse(text.strip(), mode="eval")
        return _convert(tree.body, key, text)
    except SyntaxError as exc:
        raise HyperparamsError(f"{key}: {_shown(text)} is not a valid expression: "
                               f"{exc.msg}") from exc
    except (RecursionError, MemoryError) as exc:
        raise HyperparamsError(f"{key}: {_shown(text)} is nested too deeply to parse "
                               f"({type(exc).__name__})") from exc


def parse_mapping(value: Any, key: str) -> dict[str, Any]:
    """A ``*_kwargs`` / ``normalize`` value: a YAML mapping or a dict(...) / {...} string."""
    if isinstance(value, str):
        value = parse_expression(value, key)
    if not isinstance(value, dict):
        raise HyperparamsError(f"{key}: expected a mapping or a dict(...) string, got {value!r}")
    return {str(k): (parse_mapping(v, f"{key}.{k}") if isinstance(v, dict) else v)
            for k, v in value.items()}
