"""Response table: the exact traction model tabulated over (slope, slip, e, H).

Stepping the exact solver costs milliseconds; an RL step has to cost microseconds. A
:class:`ResponseTable` samples the model once on a regular 4-D grid and interpolates
multilinearly between the nodes; it also stores the optimum over the safety box at
every (slope, slip) node, found by an optimiser passed in (default
:func:`slope_env.model.optima.optimum_at_slip`).

Modules: :mod:`.grid` (channels, :class:`TableGrid`), :mod:`.interpolation`
(:class:`Interpolator`), :mod:`.build` (:class:`ResponseTable`, :func:`get_table`, the
:class:`TractionModelLike` protocol), :mod:`.cache` (folder, verified ``.npz`` files,
LRU pruning, keys, the one in-process memo). The names below are the public API.
"""

from .build import (
    TABLE_FORMAT,
    Optimiser,
    ResponseTable,
    TractionModelLike,
    box_optimum,
    default_optimiser,
    get_table,
    table_key,
)
from .cache import (
    CACHE_MAX_MB,
    TableCacheWarning,
    cache_dir,
    cache_max_bytes,
    clear_memory,
    model_identity,
    prune_cache,
)
from .grid import CH, CHANNELS, MODEL_CHANNELS, OPTIMUM_CHANNELS, TableGrid
from .interpolation import Interpolator

__all__ = [
    "MODEL_CHANNELS", "OPTIMUM_CHANNELS", "CHANNELS", "CH", "TableGrid", "ResponseTable",
    "Interpolator", "TableCacheWarning", "TractionModelLike", "Optimiser", "cache_dir",
    "cache_max_bytes", "prune_cache", "model_identity", "table_key", "get_table",
    "box_optimum", "default_optimiser", "clear_memory", "TABLE_FORMAT", "CACHE_MAX_MB",
]
