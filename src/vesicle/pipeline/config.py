r"""Checks of a workflow configuration that its JSON schema cannot make.

The schema ``workflow/schemas/config.schema.yaml`` gives every key its type and default
and refuses unknown keys; :func:`validate_config` then checks what a schema cannot state,
or states only without the key path.  The workflow calls it right after the schema (at
the top of ``workflow/rules/common.smk``, the Snakefile's first include; docs/pipeline.md),
so that a bad config stops the run at parse time, before any job starts:

* grids (``{start, stop, step}`` or a list of values): the step is positive, ``stop`` is
  not below ``start`` (the grid is not empty), a list is non-empty, finite, strictly
  increasing and free of duplicates; rod lengths lie in (0, 100], ring radii are > 0
  (radii beyond the geometric limits of a v are allowed: they are recorded as
  ``infeasible``);
* reduced volumes lie in (0, 1] and are not repeated;
* the initial shapes belong to the family: ``symmetric``/``asymmetric`` for a rod,
  ``prolate``/``oblate`` for a ring;
* every N is an even integer >= 16;
* the spontaneous curvatures C0 of Eq. 1 of a sweep (``rod.c0``, ``ring.c0``): a non-empty
  list of numbers in [-C0_MAX, C0_MAX] (the range :class:`vesicle.model.dynamics.Problem`
  accepts), none repeated; the boundaries traced in c0 (``c0_curves.rod``, ``c0_curves.ring``), when
  enabled, need two c0 or more, a ``v`` in (0, 1] and a ``c0_start`` within the range of
  the c0;
* the located boundaries (``boundaries.rod``, ``boundaries.ring``): their reduced volumes
  as those of a sweep, their N as any N, a positive ``tol`` and ``max_wall``;
* the traced boundaries (``curves.rod``, ``curves.ring``): a start volume ``v_start``
  in (0, 1] and, where the family's boundaries have two volumes or more (the curves are
  traced over their range), within that range; a positive ``max_wall``.

Every problem is reported with its key path (``ring.r.stop``, ``rod.v[1]``,
``typical_shapes.ring[0].init``) and the reason.  The module imports nothing heavy, so
that checking a config costs nothing at Snakefile parse time; the families come from
the registry (:mod:`vesicle.pipeline.families`), its other constants are tested against the
solvers' own (``vesicle.model.shapes.N_MIN``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from numbers import Real

from vesicle.errors import ParameterError
from vesicle.pipeline.families import FAMILIES, FILAMENTS

__all__ = [
    "C0_MAX",
    "CURVES_V_START",
    "FAMILY_INITS",
    "ROD_LENGTH_MAX",
    "ConfigError",
    "validate_config",
]

#: the initial shapes of each sweep family (the registry :data:`vesicle.pipeline.families.FAMILIES`)
FAMILY_INITS: dict[str, tuple[str, ...]] = {name: FAMILIES[name].inits for name in FILAMENTS}
#: the grid key of each sweep family
FAMILY_GRID = {name: FAMILIES[name].parameter for name in FILAMENTS}
#: the longest rod a problem accepts (:class:`vesicle.model.dynamics.Problem`)
ROD_LENGTH_MAX = 100.0
#: the largest |c0| a problem accepts (:class:`vesicle.model.dynamics.Problem`)
C0_MAX = 50.0
#: the smallest number of grid intervals (:data:`vesicle.model.shapes.N_MIN`)
N_MIN = 16
#: the reduced volume the traced boundaries start from when ``curves.<family>.v_start``
#: is null (:data:`vesicle.pipeline.traced_boundaries.V_START`; the workflow moves it into the
#: range of the family's boundary volumes)
CURVES_V_START = 0.7
#: grid values are compared after rounding to this many decimals, as
#: :func:`vesicle.pipeline.sweep.grid_from_spec` rounds them
_DECIMALS = 10


class ConfigError(ParameterError):
    """A configuration that cannot be run: a :class:`~vesicle.errors.ParameterError`
    whose ``name`` is the key path of the first problem and ``valid`` its reason.

    Attributes
    ----------
    problems : list of (path, reason)
        Every problem found: the key path (``"ring.r.stop"``) and what is wrong with it.
    path, reason : str
        Those of the first problem.
    """

    def __init__(self, problems: Sequence[tuple[str, str]]):
        self.problems = list(problems)
        self.path, self.reason = self.problems[0]
        lines = [f"{path}: {reason}" for path, reason in self.problems]
        if len(lines) == 1:
            message = lines[0]
        else:
            message = f"{len(lines)} problems:\n" + "\n".join(f"  {line}" for line in lines)
        self.name, self.value, self.valid = self.path, None, self.reason
        ValueError.__init__(self, message)


class _Checker:
    """Collects the problems of one config."""

    def __init__(self) -> None:
        self.problems: list[tuple[str, str]] = []

    def fail(self, path: str, reason: str) -> None:
        self.problems.append((path, reason))

    # ------------------------------------------------------------------ scalars

    def number(self, path: str, value: object) -> float | None:
        """``value`` as a finite float, or None (and a problem)."""
        if isinstance(value, bool) or not isinstance(value, Real):
            self.fail(path, f"must be a number, got {value!r}")
            return None
        x = float(value)
        if not math.isfinite(x):
            self.fail(path, f"must be finite, got {value!r}")
            return None
        return x

    def positive(self, path: str, key: str, value: object) -> float | None:
        """``value`` of ``key`` (at ``path``) as a float > 0, or None (and a problem)."""
        x = self.number(path, value)
        if x is not None and x <= 0.0:
            self.fail(path, f"{key} = {value!r} must be > 0")
            return None
        return x

    def volume(self, path: str, value: object) -> float | None:
        """A reduced volume in (0, 1]."""
        x = self.number(path, value)
        if x is not None and not 0.0 < x <= 1.0:
            self.fail(path, f"reduced volume v = {value!r} must lie in (0, 1]")
            return None
        return x

    def length(self, path: str, value: object, family: str) -> float | None:
        """A rod length in (0, ROD_LENGTH_MAX] or a ring radius > 0."""
        x = self.number(path, value)
        if x is None:
            return None
        if family == "rod" and not 0.0 < x <= ROD_LENGTH_MAX:
            self.fail(path, f"rod length {value!r} must lie in (0, {ROD_LENGTH_MAX:g}]")
            return None
        if family == "ring" and not x > 0.0:
            self.fail(path, f"ring radius {value!r} must be > 0")
            return None
        return x

    def grid_n(self, path: str, value: object, optional: bool = False) -> None:
        """A number of grid intervals: an even integer >= N_MIN (or None if optional)."""
        if value is None and optional:
            return
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(path, f"must be an even integer >= {N_MIN}, got {value!r}")
        elif value < N_MIN:
            self.fail(path, f"N = {value} is too small: must be an even integer >= {N_MIN}")
        elif value % 2:
            self.fail(
                path,
                f"N = {value} is odd: must be an even integer >= {N_MIN} "
                "(a node must sit on the equator)",
            )

    def init(self, path: str, value: object, family: str) -> None:
        choices = FAMILY_INITS[family]
        if value not in choices:
            self.fail(
                path,
                f"init {value!r} is not a {family} initial shape: must be one of "
                f"{', '.join(choices)}",
            )

    # ------------------------------------------------------------------ lists

    def _list(self, path: str, values: object, what: str) -> list | None:
        if isinstance(values, str | bytes) or not isinstance(values, Sequence):
            self.fail(path, f"must be a list of {what}, got {values!r}")
            return None
        if not values:
            self.fail(path, f"is empty: give at least one of the {what}")
            return None
        return list(values)

    def _duplicates(self, path: str, values: list, xs: list) -> None:
        """A problem for every value equal (to the grid's rounding) to an earlier one."""
        seen: dict[float, int] = {}
        for i, x in enumerate(xs):
            if x is None:
                continue
            key = round(x, _DECIMALS)
            if key in seen:
                self.fail(
                    f"{path}[{i}]",
                    f"duplicate value {values[i]!r} (the same as {path}[{seen[key]}])",
                )
            else:
                seen[key] = i

    def volumes(self, path: str, values: object) -> None:
        """A list of reduced volumes, each in (0, 1], none repeated."""
        vs = self._list(path, values, "reduced volumes")
        if vs is None:
            return
        xs = [self.volume(f"{path}[{i}]", v) for i, v in enumerate(vs)]
        self._duplicates(path, vs, xs)

    def curvatures(self, path: str, values: object) -> list[float]:
        """A list of spontaneous curvatures, each in [-C0_MAX, C0_MAX], none repeated; the
        valid ones."""
        cs = self._list(path, values, "spontaneous curvatures")
        if cs is None:
            return []
        xs = [self.number(f"{path}[{i}]", c) for i, c in enumerate(cs)]
        for i, x in enumerate(xs):
            if x is not None and not -C0_MAX <= x <= C0_MAX:
                self.fail(
                    f"{path}[{i}]",
                    f"spontaneous curvature c0 = {cs[i]!r} must lie in [{-C0_MAX:g}, {C0_MAX:g}]",
                )
                xs[i] = None
        self._duplicates(path, cs, xs)
        return [x for x in xs if x is not None]

    def inits(self, path: str, values: object, family: str) -> None:
        """A list of the family's initial shapes, none repeated."""
        names = self._list(path, values, f"{family} initial shapes")
        if names is None:
            return
        for i, name in enumerate(names):
            self.init(f"{path}[{i}]", name, family)
            if name in names[:i]:
                self.fail(f"{path}[{i}]", f"duplicate init {name!r}")

    def lengths(self, path: str, values: object, family: str) -> None:
        """A list of rod lengths or ring radii in any order (drawn insets, extra radii)."""
        if isinstance(values, str | bytes) or not isinstance(values, Sequence):
            self.fail(path, f"must be a list of numbers, got {values!r}")
            return
        for i, x in enumerate(values):
            self.length(f"{path}[{i}]", x, family)

    def grid(self, path: str, spec: object, family: str) -> None:
        """A grid of rod lengths or ring radii: ``{start, stop, step}`` or a list."""
        if isinstance(spec, Mapping):
            self._range_grid(path, spec, family)
            return
        values = self._list(path, spec, "grid values")
        if values is None:
            return
        xs = [self.length(f"{path}[{i}]", x, family) for i, x in enumerate(values)]
        self._duplicates(path, values, xs)
        last = None
        for i, x in enumerate(xs):
            if x is None:
                continue
            key = round(x, _DECIMALS)
            if last is not None and key < last[1]:
                self.fail(
                    f"{path}[{i}]",
                    f"grid values must increase: {values[i]!r} comes after "
                    f"{values[last[0]]!r} ({path}[{last[0]}])",
                )
            if last is None or key > last[1]:
                last = (i, key)

    def _range_grid(self, path: str, spec: Mapping, family: str) -> None:
        missing = [k for k in ("start", "stop", "step") if k not in spec]
        for key in missing:
            self.fail(f"{path}.{key}", "missing: a grid needs start, stop and step")
        for key in spec:
            if key not in ("start", "stop", "step"):
                self.fail(f"{path}.{key}", "unknown key: a grid has start, stop and step")
        if missing:
            return
        start = self.length(f"{path}.start", spec["start"], family)
        stop = self.number(f"{path}.stop", spec["stop"])
        step = self.number(f"{path}.step", spec["step"])
        if step is not None and step <= 0.0:
            self.fail(f"{path}.step", f"step = {spec['step']!r} must be > 0")
            return
        if start is None or stop is None or step is None:
            return
        if stop < start:
            self.fail(
                f"{path}.stop",
                f"stop = {spec['stop']!r} is below start = {spec['start']!r}: the grid is "
                "empty (the values run from start up to stop)",
            )
            return
        count = math.floor((stop - start) / step + 1e-9) + 1
        self.length(f"{path}.stop", start + step * (count - 1), family)


def _section(cfg: Mapping, key: str) -> Mapping:
    value = cfg.get(key)
    return value if isinstance(value, Mapping) else {}


def _boundary_span(cfg: Mapping, family: str) -> tuple[float, float, str] | None:
    """(smallest, largest, key) of the volumes the boundaries of ``family`` are located at
    (``boundaries.<family>.v``, null: the sweep's ``<family>.v``), if they are two or more
    valid volumes (the curves are traced over that range), else None."""
    located = _section(_section(cfg, "boundaries"), family)
    source, values = f"boundaries.{family}.v", located.get("v")
    if values is None:
        source, values = (
            f"{family}.v (boundaries.{family}.v is null)",
            _section(cfg, family).get("v"),
        )
    if isinstance(values, str | bytes) or not isinstance(values, Sequence):
        return None
    xs = set()
    for x in values:
        if isinstance(x, bool) or not isinstance(x, Real) or not 0.0 < float(x) <= 1.0:
            return None  # refused as a volume list already
        xs.add(round(float(x), _DECIMALS))
    if len(xs) < 2:
        return None
    return min(xs), max(xs), source


def _check_sweeps(check: _Checker, cfg: Mapping) -> None:
    """The sweeps (``N``, ``rod``, ``ring``): grids, volumes, inits, N and c0."""
    if "N" in cfg:
        check.grid_n("N", cfg["N"])
    for family, grid in FAMILY_GRID.items():
        section = _section(cfg, family)
        if "v" in section:
            check.volumes(f"{family}.v", section["v"])
        if grid in section:
            check.grid(f"{family}.{grid}", section[grid], family)
        if "inits" in section:
            check.inits(f"{family}.inits", section["inits"], family)
        if "N" in section:
            check.grid_n(f"{family}.N", section["N"], optional=True)
        if "c0" in section:
            check.curvatures(f"{family}.c0", section["c0"])


def _check_c0_curves(check: _Checker, cfg: Mapping) -> None:
    """The boundaries traced in c0 (``c0_curves.rod``, ``c0_curves.ring``), when enabled."""
    for family in FAMILY_GRID:
        section = _section(_section(cfg, "c0_curves"), family)
        if not section.get("enabled"):
            continue
        path = f"c0_curves.{family}"
        raw = _section(cfg, family).get("c0", [0.0])
        c0s = sorted({round(float(x), _DECIMALS) for x in raw if isinstance(x, Real)})
        if len(c0s) < 2:
            check.fail(
                f"{path}.enabled",
                f"tracing in c0 needs two c0 or more in {family}.c0, got {raw!r}",
            )
        if section.get("v") is not None:
            check.volume(f"{path}.v", section["v"])
        if section.get("c0_start") is not None:
            x = check.number(f"{path}.c0_start", section["c0_start"])
            if x is not None and len(c0s) >= 2 and not c0s[0] <= round(x, _DECIMALS) <= c0s[-1]:
                check.fail(
                    f"{path}.c0_start",
                    f"c0_start = {section['c0_start']!r} must lie in [{c0s[0]:g}, "
                    f"{c0s[-1]:g}], the range of {family}.c0",
                )
        if section.get("max_wall") is not None:
            check.positive(f"{path}.max_wall", "max_wall", section["max_wall"])


def _check_typical_shapes(check: _Checker, cfg: Mapping) -> None:
    """The typical shapes (``typical_shapes.<family>[i]``)."""
    shapes = _section(cfg, "typical_shapes")
    for family, grid in FAMILY_GRID.items():
        for i, point in enumerate(shapes.get(family) or []):
            path = f"typical_shapes.{family}[{i}]"
            if not isinstance(point, Mapping):
                check.fail(path, f"must be a mapping {{v, {grid}, init?}}, got {point!r}")
                continue
            if "v" in point:
                check.volume(f"{path}.v", point["v"])
            if grid in point:
                check.length(f"{path}.{grid}", point[grid], family)
            if "init" in point:
                check.init(f"{path}.init", point["init"], family)


def _check_rod_figures(check: _Checker, cfg: Mapping) -> None:
    """The rod figure settings (``rod_figures``)."""
    rod_figures = _section(cfg, "rod_figures")
    if "N" in rod_figures:
        check.grid_n("rod_figures.N", rod_figures["N"], optional=True)
    for fig in ("fig1", "fig2"):
        section = _section(rod_figures, fig)
        if "v" in section:
            check.volume(f"rod_figures.{fig}.v", section["v"])
        if "ell" in section:
            check.grid(f"rod_figures.{fig}.ell", section["ell"], "rod")
        if "insets" in section:
            check.lengths(f"rod_figures.{fig}.insets", section["insets"], "rod")


def _check_ring_figures(check: _Checker, cfg: Mapping) -> None:
    """The ring figure settings (``ring_figures``)."""
    ring_figures = _section(cfg, "ring_figures")
    if ring_figures.get("v") is not None:
        check.volume("ring_figures.v", ring_figures["v"])
    if ring_figures.get("r") is not None:
        check.grid("ring_figures.r", ring_figures["r"], "ring")
    if ring_figures.get("extra_r") is not None:
        check.lengths("ring_figures.extra_r", ring_figures["extra_r"], "ring")
    if "N" in ring_figures:
        check.grid_n("ring_figures.N", ring_figures["N"], optional=True)
    for i, inset in enumerate(ring_figures.get("insets") or []):
        path = f"ring_figures.insets[{i}]"
        if not isinstance(inset, Mapping):
            check.fail(path, f"must be a mapping {{init, r}}, got {inset!r}")
            continue
        if "init" in inset:
            check.init(f"{path}.init", inset["init"], "ring")
        if "r" in inset:
            check.length(f"{path}.r", inset["r"], "ring")


def _check_located(check: _Checker, cfg: Mapping) -> None:
    """The located boundaries (``boundaries.rod``, ``boundaries.ring``)."""
    located = _section(cfg, "boundaries")
    for family in FAMILY_GRID:
        section = located.get(family)
        if section is None:
            continue
        path = f"boundaries.{family}"
        if not isinstance(section, Mapping):
            check.fail(path, f"must be a mapping {{v, N, tol, max_wall}}, got {section!r}")
            continue
        if section.get("v") is not None:
            check.volumes(f"{path}.v", section["v"])
        if "N" in section:
            check.grid_n(f"{path}.N", section["N"], optional=True)
        for key in ("tol", "max_wall"):
            if section.get(key) is not None:
                check.positive(f"{path}.{key}", key, section[key])


def _check_traced(check: _Checker, cfg: Mapping) -> None:
    """The traced boundaries (``curves.rod``, ``curves.ring``)."""
    traced = _section(cfg, "curves")
    for family in FAMILY_GRID:
        section = traced.get(family)
        if section is None:
            continue
        path = f"curves.{family}"
        if not isinstance(section, Mapping):
            check.fail(path, f"must be a mapping {{v_start, max_wall}}, got {section!r}")
            continue
        if section.get("v_start") is not None:
            x = check.volume(f"{path}.v_start", section["v_start"])
            span = _boundary_span(cfg, family)
            if x is not None and span is not None:
                lo, hi, source = span
                if not lo <= round(x, _DECIMALS) <= hi:
                    check.fail(
                        f"{path}.v_start",
                        f"v_start = {section['v_start']!r} must lie in [{lo:g}, {hi:g}], the "
                        f"range of the volumes the boundaries are traced over ({source})",
                    )
        if section.get("max_wall") is not None:
            check.positive(f"{path}.max_wall", "max_wall", section["max_wall"])


def _check_impurity(check: _Checker, cfg: Mapping) -> None:
    """The impurity settings (``impurity``)."""
    impurity = _section(cfg, "impurity")
    if "n" in impurity:
        check.grid_n("impurity.n", impurity["n"], optional=True)


def validate_config(cfg: Mapping) -> None:
    """Refuse a workflow configuration that cannot be run as meant.

    Checks the grids, the reduced volumes, the initial shapes and the values of N of the
    sweeps (``rod``, ``ring``), the located and traced boundaries (``boundaries``,
    ``curves``), the typical shapes, and the rod, ring and impurity figure settings (see
    the module docstring).  Keys absent from ``cfg`` are not checked, so it can be given a
    config before or after the schema has filled in the defaults.

    Parameters
    ----------
    cfg : mapping
        The configuration, as the Snakefile's ``config``.

    Raises
    ------
    ConfigError
        Listing every problem with its key path (``ring.r.stop``) and the reason.
    """
    check = _Checker()
    _check_sweeps(check, cfg)
    _check_c0_curves(check, cfg)
    _check_typical_shapes(check, cfg)
    _check_rod_figures(check, cfg)
    _check_ring_figures(check, cfg)
    _check_located(check, cfg)
    _check_traced(check, cfg)
    _check_impurity(check, cfg)
    if check.problems:
        raise ConfigError(check.problems)
