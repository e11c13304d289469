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

Besides the registered methods, a variant may name a baseline from another library
(:data:`~chainedform.compare._baselines.BASELINES`, e.g. ``"control_ocp"``: python-control's
``solve_ocp``); it is given ``total_duration = T``.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass, field
from typing import Any

from ..errors import ChartError, InfeasibleError, NotAtRestError
from ..model import SECOND_ORDER
from ..planners import available_methods, get_method, plan
from ..plans import Plan
from ._baselines import BASELINES, get_baseline
from ._problems import Problem

__all__ = [
    "EXTRA_VARIANTS",
    "MethodVariant",
    "check_variant",
    "default_variants",
    "parse_variant",
    "plan_variant",
    "variant_options",
]

#: Variants added to the default campaign after each registered method (when it
#: accepts their options): energy-optimised state switching beside the paper's, and the
#: minimum time under unit input bounds (min_time, and the transcription with that objective).
EXTRA_VARIANTS: dict[str, tuple[str, ...]] = {
    "state_switching": ("state_switching:sequence='two_level',objective='energy'",),
    "min_time": ("min_time:max_input=(1.0,1.0)",),
    "ocp": ("ocp:objective='time',max_input=(1.0,1.0)",),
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
        unknown = sorted(set(self.options) - _accepted_options(self.method))
        if unknown:
            raise ValueError(
                f"method variant {self.method!r}: unknown option(s) {', '.join(unknown)}; "
                f"accepted: {', '.join(sorted(_accepted_options(self.method))) or 'none'}"
            )
        if not self.label:
            text = ",".join(f"{k}={v!r}" for k, v in sorted(self.options.items()))
            object.__setattr__(self, "label", f"{self.method}:{text}" if text else self.method)


def _accepted_options(method: str) -> set[str]:
    """Options of a registered method or of a baseline (``ValueError`` for neither)."""
    baseline = get_baseline(method)
    if baseline is not None:
        return set(baseline.options)
    try:
        return set(get_method(method).options)
    except ValueError as exc:
        raise ValueError(f"{exc}; baselines from other libraries: {', '.join(BASELINES)}") from None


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
    """Split on commas outside brackets and quotes, so ``max_input=(1,2)`` and
    ``warm_start="state_switching:sequence='two_level',objective='energy'"`` stay one item."""
    out, depth, cur, quote = [], 0, "", ""
    for ch in text:
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
        if ch == "," and depth == 0 and not quote:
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
    options = dict(variant.options)
    baseline = get_baseline(variant.method)
    if baseline is not None:
        options["total_duration"] = problem.duration
        _resolve_warm_start(options, problem)
        return options
    spec = get_method(variant.method)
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
    if "warm_start" in spec.options:
        _resolve_warm_start(options, problem)
    return options


def _resolve_warm_start(options: dict[str, Any], problem: Problem) -> None:
    """Replace a ``warm_start`` given as a method variant by its plan of ``problem``."""
    warm = options.get("warm_start")
    if isinstance(warm, str):
        options["warm_start"] = plan_variant(parse_variant(warm), problem)


def plan_variant(
    variant: MethodVariant, problem: Problem, options: dict[str, Any] | None = None
) -> Plan:
    """Plan ``problem`` with ``variant`` (a registered method or a baseline).

    ``options`` are the result of :func:`variant_options` (computed when not given).
    """
    opts = variant_options(variant, problem) if options is None else options
    baseline = get_baseline(variant.method)
    if baseline is not None:
        return baseline.solve(problem.start, problem.goal, **opts)
    result = plan(problem.start, problem.goal, method=variant.method, **opts)
    if not isinstance(result, Plan):
        raise TypeError(f"method {variant.label!r} returned {type(result).__name__}, not a Plan")
    return result


def check_variant(variant: MethodVariant, problem: Problem) -> None:
    """Refuse a variant whose option values are bad, before a campaign starts.

    A registered method is run on the trivial problem (start = goal = ``problem.goal``),
    which every planner answers with an empty plan after validating its options; a
    baseline checks its options itself (and that its library is installed).

    Raises
    ------
    ValueError
        Naming the variant, for a bad option value (a ``TypeError`` of the method included).
    ImportError
        When a baseline's library is missing.
    """
    baseline = get_baseline(variant.method)
    try:
        if baseline is not None:
            baseline.check(dict(variant.options))
            warm = variant.options.get("warm_start")
            if isinstance(warm, str):
                check_variant(parse_variant(warm), problem)
            return
        trivial = Problem(-1, "rest", problem.goal, problem.goal, problem.duration)
        plan_variant(variant, trivial)
    except (ValueError, TypeError) as exc:
        if isinstance(exc, (NotAtRestError, InfeasibleError, ChartError)):
            return  # about a problem, not about the options
        raise ValueError(f"method variant {variant.label!r}: {exc}") from None


def default_variants() -> list[MethodVariant]:
    """Every registered method that plans for the paper's system (the campaign's model),
    with its defaults, plus the applicable :data:`EXTRA_VARIANTS`.

    A variant that cannot run on the campaign's problems as it stands (a method that needs
    an option the campaign does not give, such as input bounds) is left out; name it with
    its options in ``methods`` to run it.
    """
    from ._problems import paper_problem

    probe = paper_problem()
    out = []
    for name in available_methods():
        if SECOND_ORDER not in get_method(name).capabilities.models:
            continue
        candidates = [MethodVariant(name)]
        for text in EXTRA_VARIANTS.get(name, ()):
            try:
                candidates.append(parse_variant(text))
            except ValueError:  # the method does not (yet) accept these options
                continue
        for variant in candidates:
            try:
                check_variant(variant, probe)
            except (ValueError, ImportError):
                continue
            out.append(variant)
    return out
