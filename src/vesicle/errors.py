"""Errors raised for bad input, and the validators that raise them.

Every invalid argument raises :class:`ParameterError`, a :class:`ValueError` subclass whose
message names the parameter, the value given and the valid range.  The command line turns
it into one line on stderr and exit status 2.
"""

from __future__ import annotations

import math
from numbers import Real


class ParameterError(ValueError):
    """A parameter outside its valid range.

    Attributes
    ----------
    name : the parameter's name as the user spells it (``"v"``, ``"--n"``, ``"ell"``)
    value : the value given
    valid : a human-readable statement of the valid range
    """

    def __init__(self, name: str, value: object, valid: str):
        self.name = name
        self.value = value
        self.valid = valid
        super().__init__(f"invalid {name}={value!r}: {valid}")


def check_finite(name: str, value: object) -> float:
    """Return ``value`` as a float, refusing non-numbers, NaN and infinities."""
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ParameterError(name, value, "must be a finite real number")
    x = float(value)
    if not math.isfinite(x):
        raise ParameterError(name, value, "must be a finite real number")
    return x


def check_range(
    name: str,
    value: object,
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
) -> float:
    """Return ``value`` as a float if it lies in the stated interval, else raise."""
    x = check_finite(name, value)
    left = "(" if lo_open else "["
    right = ")" if hi_open else "]"
    desc = f"must lie in {left}{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}{right}"
    if lo is not None and (x < lo or (lo_open and x == lo)):
        raise ParameterError(name, value, desc)
    if hi is not None and (x > hi or (hi_open and x == hi)):
        raise ParameterError(name, value, desc)
    return x


def check_int(name: str, value: object, lo: int, hi: int | None = None) -> int:
    """Return ``value`` as an int in [lo, hi], else raise."""
    if isinstance(value, bool) or not isinstance(value, int | float) or value != int(value):
        raise ParameterError(name, value, "must be an integer")
    n = int(value)
    if n < lo or (hi is not None and n > hi):
        raise ParameterError(name, value, f"must be an integer in [{lo}, {hi if hi else 'inf'}]")
    return n


def check_choice(name: str, value: object, choices) -> str:
    """Return ``value`` if it is one of ``choices``, else raise."""
    if value not in choices:
        raise ParameterError(name, value, f"must be one of {', '.join(map(str, choices))}")
    return str(value)


class RunError(RuntimeError):
    """A fault of the machinery a job runs on, not of its input parameters: a cluster that
    cannot be reached or lost its workers, a data file that cannot be read.  Its message is
    one line that names what failed and what to change (a config key, a file); a workflow
    job reports it as that one line (:func:`vesicle.model.datasets.logged`)."""


class SchedulerError(RunError):
    """The dask.distributed scheduler of ``dask.scheduler_address`` is unreachable, or has
    had no worker for longer than ``dask.worker_timeout``, or lost a task
    (:mod:`vesicle.pipeline.dask_cluster`)."""


class DamagedFileError(RunError):
    """A data file that cannot be what it should be: truncated, not a netCDF file, or not
    a file of the expected kind (:func:`vesicle.filaments.branch_file.open_branch_file`).

    Attributes
    ----------
    path : the file
    problem : what is wrong with it
    """

    def __init__(self, path: object, problem: str):
        self.path = str(path)
        self.problem = problem
        super().__init__(
            f"damaged file {self.path}: {problem}; delete it and rerun the same command to "
            "rebuild it"
        )
