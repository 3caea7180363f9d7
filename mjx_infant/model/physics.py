"""The engine factory: the `Engine` (model/engine.py) that the infant's `sim.impl` names. It sits
apart from the engines, which import the interface, so no module imports back up."""
from __future__ import annotations

from mjx_infant.model.engine import Engine
from mjx_infant.model.infant import Infant


def make(infant: Infant, substeps: int, worlds: int = 1, effort: str = "abs_work") -> Engine:
    """`worlds`: the most simulations one batched call steps (Warp sizes its contact pool from it);
    `effort`: what the power term integrates (`engine.effort`)."""
    # Imported here: a C-engine run never needs MJX, whose import is slow and prints a notice.
    if infant.engine == "c":
        from mjx_infant.model import c_engine
        return c_engine.make(infant, substeps, effort)
    from mjx_infant.model import mjx_engine
    return mjx_engine.make(infant, substeps, worlds, effort)
