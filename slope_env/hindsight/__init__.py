"""The hindsight bound: per episode, the best return any controller can reach.

``hindsight_bound`` computes it; ``suite_bound`` keeps a verified copy in the table cache.

>>> from slope_env.hindsight import hindsight_bound
>>> [b] = hindsight_bound("SlopeTraction-v0", seeds=[1_000_000])
>>> b.lower <= b.upper
True
"""

from .bound import EpisodeBound, hindsight_bound
from .store import suite_bound
from .trajectory import BoundError

__all__ = ["BoundError", "EpisodeBound", "hindsight_bound", "suite_bound"]
