"""The BLAS and OpenMP threads of the package's computations: one by default.

The linear algebra of the solvers is many small dense and sparse operations, which a
multithreaded BLAS slows down: at v = 0.7, N = 120 ``vesicle boundaries rod`` took 11.5 s
with the default threads on a quiet 2-core machine and 6.1 s with one, and 82 s against
7.5 s while another process ran on the second core.  So the command line and the
library's entry points (the branch computations, the relaxations, the impurity runs;
decorated with :func:`limited`) run with the number of threads of the environment
variable ``VESICLE_THREADS``, 1 if it is not set::

    VESICLE_THREADS=2 vesicle boundaries rod --v 0.7

The limit holds while an entry point runs and is lifted when it returns
(:func:`threadpoolctl.threadpool_limits`, which reaches the BLAS libraries numpy and scipy
have already loaded, whatever their kind).
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable
from contextlib import contextmanager

__all__ = ["THREADS_ENV", "limited", "limits", "threads"]

#: the environment variable that sets the number of threads
THREADS_ENV = "VESICLE_THREADS"


def threads() -> int:
    """The number of BLAS/OpenMP threads: ``VESICLE_THREADS``, or 1."""
    value = os.environ.get(THREADS_ENV, "1").strip() or "1"
    try:
        n = int(value)
    except ValueError:
        from vesicle.errors import ParameterError

        raise ParameterError(THREADS_ENV, value, "must be a positive integer") from None
    if n < 1:
        from vesicle.errors import ParameterError

        raise ParameterError(THREADS_ENV, value, "must be a positive integer")
    return n


@contextmanager
def limits():
    """The BLAS and OpenMP thread pools limited to :func:`threads` while the body runs."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=threads()):
        yield


def limited(fn: Callable) -> Callable:
    """``fn`` run with its thread pools limited (:func:`limits`): an entry point."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with limits():
            return fn(*args, **kwargs)

    return wrapper
