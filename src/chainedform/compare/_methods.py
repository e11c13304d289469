"""Method variants of the campaign and how each gets the problem's duration.

A variant is a registered method plus fixed options, written
``"name"`` or ``"name:key=value,key=value"`` (values parsed as Python
literals when possible, e.g. ``"ocp:n_intervals=400"``). Every method is
given the problem's total duration ``T``:

* a variant that fixes any ``*_duration`` option keeps its durations;
* a method with piece durations (options ``phase_duration``, ``pair_duration``, ...
  other than ``total_duration``) whose variant sets no ``objective`` (the
  paper's state switching: equal phases) is planned once with every piece
  duration 1 s, giving its duration ``D``, then with every piece duration
  ``T / D`` (its own plan with equal pieces, time-scaled to ``T``);
* otherwise a method that accepts ``total_duration=`` gets ``total_duration = T``;
* otherwise it plans with its own defaults and its own duration is recorded.

A ``warm_start`` option given as a method name
(``"ocp:warm_start='state_switching'"``) is replaced by that method's plan of
the same problem, made before (and not counted in) the timed call.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass, field
from typing import Any

from ..model import SECOND_ORDER
from ..planners import available_methods, get_method, plan
from ._problems import Problem

__all__ = [
    "EXTRA_VARIANTS",
    "MethodVariant",
    "default_variants",
    "parse_variant",
    "variant_options",
]

#: Variants added to the default campaign after each registered method (when it
#: accepts their options): energy-optimised state switching beside the paper's.
EXTRA_VARIANTS: dict[str, tuple[str, ...]] = {
    "state_switching": ("state_switching:sequence='two_level',objective='energy'",),
}


@dataclass(frozen=True)
class MethodVariant:
    """A registered method with fixed options, labelled for the report.

    Parameters
    ----------
    method : str
        Name of a registered method.
    options : dict
        Fixed keyword options.
    label : str
        Name in tables and plots (default: the spec string).
    """

    method: str
    options: dict[str, Any] = field(default_factory=dict)
    label: str = ""

    def __post_init__(self) -> None:
        spec = get_method(self.method)
        unknown = sorted(set(self.options) - set(spec.options))
        if unknown:
            raise ValueError(
                f"method variant {self.method!r}: unknown option(s) {', '.join(unknown)}; "
                f"accepted: {', '.join(sorted(spec.options)) or 'none'}"
            )
        if not self.label:
            text = ",".join(f"{k}={v!r}" for k, v in sorted(self.options.items()))
            object.__setattr__(self, "label", f"{self.method}:{text}" if text else self.method)


def _literal(text: str) -> Any:
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text


def parse_variant(text: str) -> MethodVariant:
    """Parse ``"name"`` or ``"name:key=value,..."`` into a :class:`MethodVariant`.

    Raises
    ------
    ValueError
        For an unknown method, a malformed option, or an option the method rejects.
    """
    if not isinstance(text, str) or not text.strip():
        raise ValueError(
            f"a method must be a non-empty string like 'ocp:n_intervals=400', got {text!r}"
        )
    name, _, rest = text.strip().partition(":")
    options: dict[str, Any] = {}
    if rest:
        for item in _split_top_level(rest):
            key, eq, value = item.partition("=")
            if not eq or not key.strip():
                raise ValueError(
                    f"method {text!r}: options must be key=value pairs separated by commas, "
                    f"got {item!r}"
                )
            options[key.strip()] = _literal(value.strip())
    return MethodVariant(name.strip(), options, label=text.strip())


def _split_top_level(text: str) -> list[str]:
    """Split on commas outside brackets, so ``max_input=(1,2)`` stays one item."""
    out, depth, cur = [], 0, ""
    for ch in text:
        if ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
        if ch == "," and depth == 0:
            out.append(cur)
            cur = ""
        else:
            cur += ch
    if cur:
        out.append(cur)
    return out


def variant_options(variant: MethodVariant, problem: Problem) -> dict[str, Any]:
    """Keyword options for planning ``problem`` with ``variant`` (see the module docstring).

    May raise whatever the method raises for this problem (e.g. ``NotAtRestError``
    while counting phases of a method that needs rest).
    """
    spec = get_method(variant.method)
    options = dict(variant.options)
    pieces = sorted(k for k in spec.options if k.endswith("_duration") and k != "total_duration")
    if any(k.endswith("_duration") for k in options):
        pass
    elif pieces and "objective" not in options:
        unit: dict[str, Any] = {k: 1.0 for k in pieces}
        probe = plan(problem.start, problem.goal, method=variant.method, **options, **unit)
        if probe.duration > 0:
            options.update({k: problem.duration / probe.duration for k in pieces})
    elif "total_duration" in spec.options:
        options["total_duration"] = problem.duration
    warm = options.get("warm_start")
    if isinstance(warm, str) and "warm_start" in spec.options:
        helper = parse_variant(warm)
        options["warm_start"] = plan(
            problem.start, problem.goal, method=helper.method, **variant_options(helper, problem)
        )
    return options


def default_variants() -> list[MethodVariant]:
    """Every registered method that plans for the paper's system (the campaign's model),
    with its defaults, plus the applicable :data:`EXTRA_VARIANTS`."""
    out = []
    for name in available_methods():
        if SECOND_ORDER not in get_method(name).capabilities.models:
            continue
        out.append(MethodVariant(name))
        for text in EXTRA_VARIANTS.get(name, ()):
            try:
                out.append(parse_variant(text))
            except ValueError:  # the method does not (yet) accept these options
                continue
    return out
