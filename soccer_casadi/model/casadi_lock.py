"""The process-wide lock under which soccer-casadi builds CasADi expressions and Functions.

CasADi's symbolic core is not thread-safe: SX and MX nodes are reference-counted
without atomic operations and small constants come from one shared cache, and
CasADi lets go of Python's GIL inside its calls. Two threads that build
expressions at the same moment (two new scenarios simulated in a thread pool,
a Dask worker with several threads) can corrupt each other's nodes, and the
process dies of a segmentation fault. Everything here that assembles a model,
a phase, an integrator or generated C holds :data:`BUILD_LOCK`; evaluating
Functions that are built needs no lock, so simulations of built models still
run side by side.
"""

from __future__ import annotations

import functools
import threading
from typing import Callable, TypeVar

#: Held while expressions or Functions are built; re-entrant, since builders call builders.
BUILD_LOCK = threading.RLock()

Result = TypeVar("Result")


def builds_expressions(function: Callable[..., Result]) -> Callable[..., Result]:
    """Decorate a function that builds CasADi expressions so it runs under :data:`BUILD_LOCK`."""

    @functools.wraps(function)
    def locked(*args, **kwargs) -> Result:
        with BUILD_LOCK:
            return function(*args, **kwargs)

    return locked
