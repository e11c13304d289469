"""Private: exact end states of level sequences of chained forms, and their coefficients.

The end map of a sequence of rest-to-rest phases (:func:`sequence_end_state`) and the
profile coefficients ``K`` and ``Q`` of the ``xi4`` residues on chains of length 4 that the
sequences of :mod:`._chain_sequences` are derived from (see ``docs/chained_sequences.md``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import lru_cache
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray, as_float_array, finite_float, positive_float

__all__ = [
    "PROFILES",
    "Step",
    "end_state",
    "position_shift_coefficient",
    "sequence_end_state",
    "u1_levels",
    "velocity_residue_coefficient",
]

Step = tuple[int, float]
"""``(moving_input, displacement)``: input 1 or 2 and the displacement of xi1 or xi2."""

PROFILES = ("sinusoid", "min_energy", "bang_bang")
"""Profile names accepted by these functions."""

#: ``A = integral_0^1 p'(s)**2 ds`` of each profile at each order it supports.
_KINETIC = {
    (1, "sinusoid"): 1.5,
    (1, "min_energy"): 1.0,
    (1, "bang_bang"): 1.0,
    (2, "sinusoid"): 1.5,
    (2, "min_energy"): 1.2,
    (2, "bang_bang"): 4.0 / 3.0,
    (3, "sinusoid"): 1.5,
    (3, "min_energy"): 10.0 / 7.0,
    (3, "bang_bang"): 23.0 / 15.0,
}


def _check_profile(order: int, profile: str) -> None:
    if profile not in PROFILES:
        raise ValueError(f"unknown profile {profile!r}; available: {', '.join(PROFILES)}")
    if order > 3 and profile != "min_energy":
        raise ValueError(f"profile {profile!r} supports orders 1 to 3, got order {order}")


def velocity_residue_coefficient(order: int, profile: str) -> float:
    """Coefficient ``K`` of the ``xi4`` velocity left by a ``u1`` phase at ``xi2 = c``.

    From rest, a ``u1`` phase of duration ``T`` moving ``xi1`` by ``D`` at the
    level ``c`` ends with ``xi4' = -K c D**2 / T`` and every higher derivative
    of ``xi4`` at zero. ``K = A`` at order 2 and ``3 A / 2`` at order 3, with
    ``A = integral_0^1 p'(s)**2 ds`` (``> 1`` for every rest-to-rest profile).

    Parameters
    ----------
    order : int
        Order ``k``, 2 or 3 (order 1 has no velocities; from order 4 on the
        residue also has higher derivatives, see :func:`four_coordinate_sequence`).
    profile : str
        One of :data:`PROFILES`.

    Returns
    -------
    float
        Sinusoid ``3/2`` (k = 2), ``9/4`` (k = 3); min_energy ``6/5``, ``15/7``;
        bang_bang ``4/3``, ``23/10``.
    """
    if order not in (2, 3):
        raise ValueError(f"the velocity residue is defined for orders 2 and 3, got {order!r}")
    _check_profile(order, profile)
    a = _KINETIC[(order, profile)]
    return a if order == 2 else 1.5 * a


def position_shift_coefficient(order: int, profile: str) -> float:
    """Coefficient ``Q`` of the ``xi4`` shift of a ``u1`` phase at ``xi2 = c``, from rest.

    The phase moves ``xi4`` by ``xi3(0) D + Q c D**2`` (plus ``xi4'(0) T``), with
    ``Q = integral_0^1 (1 - s)**(k-1) / (k-1)! p(s) p^(k)(s) ds``: ``1/2`` at
    order 1, ``(1 - A)/2`` at order 2 and ``1/2 - 3 A / 4`` at order 3 (symmetric
    profiles, ``A`` as in :func:`velocity_residue_coefficient`).

    Parameters
    ----------
    order : int
        1, 2 or 3.
    profile : str
        One of :data:`PROFILES`.

    Returns
    -------
    float
    """
    if order not in (1, 2, 3):
        raise ValueError(f"the position shift is tabulated for orders 1 to 3, got {order!r}")
    _check_profile(order, profile)
    a = _KINETIC[(order, profile)]
    return (0.5, 0.5 * (1.0 - a), 0.5 - 0.75 * a)[order - 1]


def _positions(value: ArrayLike, name: str, length: int) -> FloatArray:
    arr = as_float_array(value, name)
    if arr.shape != (length,):
        raise ValueError(f"{name} must have shape ({length},), got {arr.shape}")
    return arr


def u1_levels(start: ArrayLike, steps: Sequence[Step]) -> FloatArray:
    """Level ``xi2`` of each ``u1`` phase of ``steps``.

    Parameters
    ----------
    start : array_like, shape (n,)
        Start positions (only ``xi2`` is used).
    steps : sequence of (int, float)

    Returns
    -------
    ndarray, shape (number of u1 steps,)
    """
    xi2 = float(as_float_array(start, "start")[1])
    out: list[float] = []
    for inp, disp in steps:
        if inp == 2:
            xi2 += disp
        else:
            out.append(xi2)
    return np.array(out)


def sequence_end_state(
    order: int,
    length: int,
    start: ArrayLike,
    steps: Sequence[Step],
    profile: str = "sinusoid",
    *,
    duration: float = 1.0,
    duration_ratio: float = 1.0,
) -> FloatArray:
    """Exact end state of ``steps`` from rest at ``start`` (any steps, not only planned ones).

    Order 1 (any length): a ``u1`` phase maps ``(xi2..xin)`` to
    ``exp(D N)(xi2..xin)``, ``N`` the shift ``xi_j <- xi_{j-1}``, i.e.
    ``xi_j += sum_{m=1}^{j-2} xi_{j-m} D**m / m!``. Length 3 (any order):
    ``xi3 += xi2 D``. Length 4, order 2 or 3: with ``w = xi4' T``,
    ``xi4 += xi3 D + Q c D**2 + w``, then ``xi3 += c D`` and ``w -= K c D**2``
    (``Q``, ``K`` from :func:`position_shift_coefficient` and
    :func:`velocity_residue_coefficient`); a ``u2`` phase adds ``rho w`` to ``xi4``.

    Parameters
    ----------
    order, length : int
        As in :func:`chain_sequence`.
    start : array_like, shape (length,)
        Rest positions.
    steps : sequence of (int, float)
    profile : str, default "sinusoid"
    duration : float, default 1.0
        ``T`` of every ``u1`` phase in s (only the returned velocity depends on it).
    duration_ratio : float, default 1.0
        Duration of every ``u2`` phase over ``T``.

    Returns
    -------
    ndarray, shape (order * length,)
        The state in the model's derivative-major layout.
    """
    _check_profile(order, profile)
    x = _positions(start, "start", length).tolist()  # Python floats: scalar steps are faster
    t = positive_float(duration, "duration")
    rho = finite_float(duration_ratio, "duration_ratio")
    if not (order == 1 or length == 3 or (length == 4 and order in (2, 3))):
        raise ValueError(f"no closed form for order {order} and length {length}")
    return end_state(order, x, steps, profile, t, rho)


def end_state(
    order: int, x: list[float], steps: Sequence[Step], profile: str, t: float, rho: float
) -> FloatArray:
    """:func:`sequence_end_state` for arguments already checked.

    ``x`` holds the start positions as Python floats (it is overwritten with the end
    positions); ``t`` and ``rho`` are the duration and the duration ratio.
    """
    length = len(x)
    out = np.zeros(order * length)
    if not (length == 4 and order in (2, 3)):
        x[:] = _shift_map(length)(x, steps)
        out[:length] = x
        return out
    k_res = velocity_residue_coefficient(order, profile)
    q_pos = position_shift_coefficient(order, profile)
    w = 0.0
    for inp, disp in steps:
        if inp == 2:
            x[1] += disp
            x[3] += rho * w
            continue
        if inp != 1:
            raise ValueError(f"moving_input must be 1 or 2, got {inp!r}")
        c = x[1]
        x[3] += x[2] * disp + q_pos * c * disp * disp + w
        w -= k_res * c * disp * disp
        x[2] += c * disp
        x[0] += disp
    out[:length] = x
    out[length + 3] = w / t
    return out


#: The generated end map's message for a step that is neither ``u1`` nor ``u2``.
_BAD_INPUT = '                f"moving_input must be 1 or 2, got {inp!r}"'


@lru_cache(maxsize=32)
def _shift_map(length: int) -> Callable[[list[float], Sequence[Step]], list[float]]:
    """The end map of steps on ``(xi1..xin)`` when a ``u1`` phase acts by ``exp(D N)``.

    A ``u1`` phase moving ``xi1`` by ``D`` sets ``xi_j`` to
    ``xi_j + 0.0 + sum_{m=1}^{j-2} xi_{j-m} D**m / m!`` (the old values, summed in the
    order of ``m``; ``D**m / m!`` built as ``(D**(m-1) / (m-1)!) * D / m``); a ``u2``
    phase adds its displacement to ``xi2``. The map is compiled once per length as
    straight-line code on local floats: for a few multiply-adds per coordinate the
    loop bookkeeping, not the arithmetic, is what a loop would spend its time on.
    """
    names = [f"x{j}" for j in range(length)]
    lines = [f"    {', '.join(names)}, = x", "    for inp, d in steps:"]
    lines += ["        if inp == 2:", "            x1 += d", "            continue"]
    lines += ["        if inp != 1:", "            raise ValueError(", _BAD_INPUT, "            )"]
    for m in range(2, length - 1):
        lines.append(f"        t{m} = {'d' if m == 2 else f't{m - 1}'} * d / {m}")
    for j in range(length - 1, 1, -1):  # highest first: each sum reads the old values
        terms = [f"x{j - m} * {'d' if m == 1 else f't{m}'}" for m in range(1, j)]
        lines.append(f"        x{j} = x{j} + 0.0 + {' + '.join(terms)}")
    lines += ["        x0 += d", f"    return [{', '.join(names)}]"]
    source = "def shift_map(x, steps):\n" + "\n".join(lines) + "\n"
    scope: dict[str, Any] = {}
    exec(compile(source, f"<chain end map, length {length}>", "exec"), scope)
    return cast("Callable[[list[float], Sequence[Step]], list[float]]", scope["shift_map"])
