"""`anneal.mode` -> the strategy that runs it: each strategy file declares its `modes`, and a new
one is listed here once."""
from __future__ import annotations

from mjx_infant.optim import chains, es, tempering, walkers
from mjx_infant.optim.strategy import Strategy

MODES: dict[str, type[Strategy]] = {mode: cls for cls in (walkers.Walkers, chains.Chains, tempering.Tempering,
                                                          es.EvolutionStrategy) for mode in cls.modes}
