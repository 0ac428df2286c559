"""YAML read as data, strictly: :func:`load_yaml` (``yaml.safe_load`` that refuses a key given
twice in one mapping, and turns every failure into one :class:`YamlError` line).

PyYAML keeps the last of two equal keys without a word; in a hyperparameter file or a run's
``config.yml`` that silently changes what runs. Deeply nested or huge documents raise
``RecursionError`` / ``MemoryError`` inside the parser; they are refused the same way.
"""

from __future__ import annotations

from typing import Any

import yaml


class YamlError(ValueError):
    """A YAML text that cannot be read as data (one line: what, where, why)."""


class _UniqueKeyLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` whose mappings refuse a repeated key."""


def _construct_mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode, deep: bool = False
                       ) -> dict[Any, Any]:
    seen: set[Any] = set()
    for key_node, _ in node.value:  # the mapping's own keys (a "<<" merge may be overridden)
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue
        key = loader.construct_object(key_node, deep=deep)
        if not isinstance(key, (str, int, float, bool)) and key is not None:
            continue  # SafeLoader refuses an unhashable key itself
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"the key {key!r} is given twice", key_node.start_mark)
        seen.add(key)
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
                                 _construct_mapping)


def load_yaml(text: str, what: str) -> Any:
    """Parse ``text`` (named ``what`` in errors, e.g. a path) as YAML data.

    Raises :class:`YamlError` (one line) for invalid YAML, a repeated key, or a document
    too deep or too large for the parser.
    """
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise YamlError(f"{what} is not valid YAML{where}: {' '.join(str(problem).split())}"
                        ) from exc
    except (RecursionError, MemoryError) as exc:
        raise YamlError(f"{what} is nested too deeply or too large to read as YAML "
                        f"({type(exc).__name__})") from exc
