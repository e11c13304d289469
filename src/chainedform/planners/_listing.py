"""Private: the listing of the registered planners returned by :func:`chainedform.methods`.

Each method is a :class:`MethodInfo` row: its options with the defaults read from its
``solve`` function's signature, the problem bounds it honours, and the models on which it
plans, accepts moving starts and goals, and plans batches. :class:`MethodTable` holds the
rows and prints them as a table, one line per method.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..problem import PROBLEM_OPTIONS
from ._capabilities import ModelSet

if TYPE_CHECKING:
    from ._planner_spec import PlannerSpec

__all__ = ["REQUIRED", "UNDECLARED", "MethodInfo", "MethodTable", "OptionInfo", "describe_method"]


class _Required:
    """The default of an option that must be given (its signature has none)."""

    def __repr__(self) -> str:
        return "REQUIRED"


#: Marks an option without a default.
REQUIRED: Any = _Required()


class _Undeclared:
    """The default of an option the ``solve`` signature does not name (taken by ``**``)."""

    def __repr__(self) -> str:
        return "UNDECLARED"


#: Marks an option whose default the planner's signature does not declare.
UNDECLARED: Any = _Undeclared()


@dataclass(frozen=True)
class OptionInfo:
    """One keyword option of a planner.

    Parameters
    ----------
    name : str
        The keyword passed to :func:`chainedform.plan`.
    default : object
        Its default as declared by the planner's ``solve`` function (``None`` where the
        planner chooses; :data:`REQUIRED` where it must be given; :data:`UNDECLARED`
        where the signature takes it through ``**options``).
    """

    name: str
    default: Any = UNDECLARED

    def __str__(self) -> str:
        return self.name if self.default is UNDECLARED else f"{self.name}={self.default!r}"


@dataclass(frozen=True)
class MethodInfo:
    """What one registered planner accepts and supports.

    Parameters
    ----------
    name : str
        Name passed as ``method=``.
    summary : str
        One line describing the method.
    options : tuple of OptionInfo
        The method's own keyword options, by name.
    bounds : tuple of str
        The problem bounds it honours (``total_duration``, ``max_input``, ``max_abs_xi2``).
    models, moving_start, moving_goal, batch : ModelSet
        The chained forms on which it plans, accepts a start or goal with non-zero
        derivatives, and plans ``(N, ...)`` arrays in one call (``model in info.batch``).
        In the printed table ``yes`` means on every model it plans for, ``-`` on none.
    """

    name: str
    summary: str
    options: tuple[OptionInfo, ...]
    bounds: tuple[str, ...]
    models: ModelSet
    moving_start: ModelSet
    moving_goal: ModelSet
    batch: ModelSet

    def option(self, name: str) -> OptionInfo:
        """The option called ``name``; ``KeyError`` listing the options otherwise."""
        for opt in self.options:
            if opt.name == name:
                return opt
        names = ", ".join(o.name for o in self.options) or "none"
        raise KeyError(f"method {self.name!r} has no option {name!r}; its options: {names}")

    def cells(self) -> tuple[str, ...]:
        """The row's cells, in the order of :data:`MethodTable.HEADERS`."""
        return (
            self.name,
            ", ".join(map(str, self.options)) or "-",
            ", ".join(self.bounds) or "-",
            _models(self.models),
            *(_models(m, self.models) for m in (self.moving_start, self.moving_goal, self.batch)),
        )

    def __str__(self) -> str:
        return "  ".join(
            f"{h}: {c}" for h, c in zip(MethodTable.HEADERS, self.cells(), strict=True)
        )


@dataclass(frozen=True)
class MethodTable:
    """The registered planners, one :class:`MethodInfo` row each, sorted by name.

    Iterate over it, index it by position or by method name (``methods()["ocp"]``), or
    print it: ``str()`` is a table with one line per method.
    """

    rows: tuple[MethodInfo, ...]

    #: Column headers of the printed table.
    HEADERS = (
        "method",
        "options (defaults)",
        "bounds",
        "models",
        "moving start",
        "moving goal",
        "batch",
    )

    def __iter__(self) -> Iterator[MethodInfo]:
        return iter(self.rows)

    def __len__(self) -> int:
        return len(self.rows)

    def __getitem__(self, key: int | str) -> MethodInfo:
        if isinstance(key, str):
            for row in self.rows:
                if row.name == key:
                    return row
            raise KeyError(f"no method {key!r} in this listing; methods: {', '.join(self.names)}")
        return self.rows[key]

    @property
    def names(self) -> tuple[str, ...]:
        """The method names, in order."""
        return tuple(row.name for row in self.rows)

    def __str__(self) -> str:
        body = [row.cells() for row in self.rows]
        widths = [max([len(h), *(len(r[i]) for r in body)]) for i, h in enumerate(self.HEADERS)]
        lines = ["  ".join(h.ljust(w) for h, w in zip(self.HEADERS, widths, strict=True))]
        lines.append("  ".join("-" * w for w in widths))
        lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in body]
        return "\n".join(line.rstrip() for line in lines)

    def __repr__(self) -> str:
        return str(self)


def _defaults(function: Callable[..., Any] | None) -> dict[str, Any]:
    """Keyword defaults of ``function`` (``REQUIRED`` for keywords without one)."""
    if function is None:
        return {}
    try:
        params = inspect.signature(function).parameters.values()
    except (TypeError, ValueError):  # a builtin or C function without a signature
        return {}
    kinds = (inspect.Parameter.KEYWORD_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    return {
        p.name: REQUIRED if p.default is inspect.Parameter.empty else p.default
        for p in params
        if p.kind in kinds
    }


def _models(models: ModelSet, of: ModelSet | None = None) -> str:
    """``models`` described; ``"yes"`` if it is ``of``, ``"-"`` if it is empty."""
    if not models.rectangles:
        return "-"
    if of is not None and models == of:
        return "yes"
    return models.describe()


def describe_method(spec: PlannerSpec) -> MethodInfo:
    """The listing row of a registered planner."""
    caps = spec.capabilities
    defaults = _defaults(spec.solve if spec.solve is not None else spec.function)
    own = sorted(spec.method_options)
    bounds = tuple(b for b in PROBLEM_OPTIONS if b in caps.bounds or b in spec.options)
    return MethodInfo(
        name=spec.name,
        summary=spec.summary,
        options=tuple(OptionInfo(name, defaults.get(name, UNDECLARED)) for name in own),
        bounds=bounds,
        models=caps.models,
        moving_start=caps.moving_start,
        moving_goal=caps.moving_goal,
        batch=caps.batch,
    )
