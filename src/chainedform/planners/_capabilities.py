"""What a planner supports: models, moving starts and goals, problem bounds, batches."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

from ..model import ChainedForm

__all__ = ["ANY_MODEL", "NO_MODEL", "PAPER_MODEL", "Capabilities", "ModelSet"]


@dataclass(frozen=True)
class ModelSet:
    """A union of rectangles ``orders x lengths`` of chained forms.

    Parameters
    ----------
    rectangles : tuple of (orders, lengths)
        Each entry is a pair of tuples of integers, or ``None`` for "any".
    """

    rectangles: tuple[tuple[tuple[int, ...] | None, tuple[int, ...] | None], ...] = ()

    @classmethod
    def of(cls, orders: tuple[int, ...] | None, lengths: tuple[int, ...] | None) -> ModelSet:
        """One rectangle."""
        return cls(((orders, lengths),))

    def __or__(self, other: ModelSet) -> ModelSet:
        return ModelSet(self.rectangles + other.rectangles)

    def __contains__(self, model: object) -> bool:
        if not isinstance(model, ChainedForm):
            return False
        return _contains(self.rectangles, model.order, model.length)

    def describe(self) -> str:
        """Readable description, e.g. ``"order 2 with length 3; order 1 with any length"``."""
        if not self.rectangles:
            return "no model"
        parts = []
        for orders, lengths in self.rectangles:
            o = "any order" if orders is None else "order " + "/".join(map(str, orders))
            n = "any length" if lengths is None else "length " + "/".join(map(str, lengths))
            parts.append(f"{o} with {n}")
        return "; ".join(parts)


@lru_cache(maxsize=1024)  # every plan() call asks: remember the answers
def _contains(
    rectangles: tuple[tuple[tuple[int, ...] | None, tuple[int, ...] | None], ...],
    order: int,
    length: int,
) -> bool:
    return any(
        (orders is None or order in orders) and (lengths is None or length in lengths)
        for orders, lengths in rectangles
    )


ANY_MODEL = ModelSet.of(None, None)
NO_MODEL = ModelSet()
PAPER_MODEL = ModelSet.of((2,), (3,))


@dataclass(frozen=True)
class Capabilities:
    """Declared capabilities of a planner, checked by :func:`chainedform.plan`.

    Parameters
    ----------
    models : ModelSet
        Chained forms the planner plans for.
    moving_start : ModelSet
        Models on which the start may have non-zero derivatives (for order 1 every
        state is at rest, so this only matters for order >= 2).
    moving_goal : ModelSet
        Models on which the goal may have non-zero derivatives.
    batch : ModelSet
        Models on which ``(N, n_states)`` arrays are planned in one vectorised call.
    bounds : frozenset of str
        Problem fields the planner honours: ``"total_duration"``, ``"max_input"``,
        ``"max_abs_xi2"``.
    """

    models: ModelSet = PAPER_MODEL
    moving_start: ModelSet = NO_MODEL
    moving_goal: ModelSet = NO_MODEL
    batch: ModelSet = NO_MODEL
    bounds: frozenset[str] = field(default_factory=frozenset)
