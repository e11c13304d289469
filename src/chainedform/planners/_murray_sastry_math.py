"""Sinusoidal steering of first-order chained forms (Murray and Sastry, IEEE TAC 1993).

The system ``xi1' = u1``, ``xi2' = u2``, ``xi_j' = xi_{j-1} u1`` (``j = 3..n``) is
steered in stages:

* stage 1, duration ``T``: constant inputs ``u1 = D1 / T``, ``u2 = D2 / T`` take
  ``xi1``, ``xi2`` to their goals; along the way ``xi_m`` (``m >= 3``) becomes
  ``sum_{l=0}^{m-2} xi_{m-l}(0) D1**l / l! + D2 D1**(m-2) / (m-1)!``;
* stage ``j = 3..n``, one period ``T = 2 pi / w``: ``u1 = a sin(w tau)``,
  ``u2 = b cos(q w tau)`` with ``q = j - 2``. ``xi1`` and ``xi2`` come back, and
  since ``xi1`` does, ``xi_m`` changes by
  ``integral xi2 (xi1(T) - xi1)**(m-3) / (m-3)! dxi1`` whatever the state. With
  ``N = m - 2`` that is zero for ``m < j`` and otherwise

      delta xi_m = (-1)**(N+q) 2 pi b (a/2)**N C(2N, N-q) / (N! w**(N+1)),

  in particular ``delta xi_j = 2 pi b (a / 2)**q / (q! w**(q+1))``, the classic
  value. Stages run in increasing ``j``: each sets ``xi_j`` (linear in ``b``)
  and shifts only higher coordinates, by amounts known in advance.

A stage of duration ``T`` is stored as Fourier coefficients on ``w = 2 pi / T``:
``u_i(tau) = sum_j C_ij cos(j w tau) + S_ij sin(j w tau)``, ``j = 0..n-2``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray, as_float_array, finite_float, positive_float

__all__ = [
    "Convention",
    "HarmonicStage",
    "constant_stage_end",
    "end_positions",
    "stage_amplitudes",
    "stage_shift",
]

Convention = Literal["fixed_u1", "balanced"]
"""Amplitude convention of :func:`stage_amplitudes`."""


@dataclass(frozen=True)
class HarmonicStage:
    """One steering stage: inputs as Fourier series over its duration.

    Parameters
    ----------
    stage : int
        1 for the constant stage that steers ``xi1``, ``xi2``; ``j >= 3`` for
        the stage that steers ``xi_j``.
    duration : float
        ``T`` in s; the harmonics are on ``w = 2 pi / T``.
    u1_cos, u1_sin, u2_cos, u2_sin : ndarray, shape (J + 1,)
        Coefficients ``C_1j``, ``S_1j``, ``C_2j``, ``S_2j`` of harmonic ``j``
        (input units; ``S_i0`` is unused and zero).
    """

    stage: int
    duration: float
    u1_cos: FloatArray
    u1_sin: FloatArray
    u2_cos: FloatArray
    u2_sin: FloatArray

    @property
    def frequency(self) -> float:
        """``w = 2 pi / T`` in rad/s."""
        return 2.0 * math.pi / self.duration

    def inputs(self, tau: ArrayLike) -> FloatArray:
        """``(u1, u2)`` at times ``tau`` from the stage start.

        Parameters
        ----------
        tau : array_like, shape (...)
            Times in s.

        Returns
        -------
        ndarray, shape (..., 2)
        """
        t = np.asarray(tau, dtype=np.float64)
        angle = self.frequency * t[..., None] * np.arange(self.u1_cos.size)
        cos, sin = np.cos(angle), np.sin(angle)
        u1 = cos @ self.u1_cos + sin @ self.u1_sin
        u2 = cos @ self.u2_cos + sin @ self.u2_sin
        return np.stack([u1, u2], axis=-1)


def stage_shift(length: int, stage: int, a: float, b: float, duration: float) -> FloatArray:
    """Net change of every coordinate over a sinusoidal stage, from any state.

    Parameters
    ----------
    length : int
        Chain length ``n >= 3``.
    stage : int
        ``j`` in ``3..n``: ``u1 = a sin(w tau)``, ``u2 = b cos((j-2) w tau)``.
    a, b : float
        Amplitudes of ``u1`` and ``u2`` (input units).
    duration : float
        Period ``T = 2 pi / w`` in s.

    Returns
    -------
    ndarray, shape (length,)
        ``delta xi_m``: zero for ``m < j``, the closed form of the module
        docstring for ``m >= j``.
    """
    if not 3 <= stage <= length:
        raise ValueError(f"stage must be in 3..{length}, got {stage!r}")
    w = 2.0 * math.pi / positive_float(duration, "duration")
    q = stage - 2
    out = np.zeros(length)
    for m in range(stage, length + 1):
        big = m - 2
        out[m - 1] = (
            (-1) ** (big + q)
            * 2.0
            * math.pi
            * b
            * (0.5 * a) ** big
            * math.comb(2 * big, big - q)
            / (math.factorial(big) * w ** (big + 1))
        )
    return out


def constant_stage_end(positions: ArrayLike, d1: float, d2: float) -> FloatArray:
    """End positions of a stage of constant inputs moving ``xi1`` by ``d1``, ``xi2`` by ``d2``.

    The result does not depend on the duration.

    Parameters
    ----------
    positions : array_like, shape (n,)
        Positions at the stage start.
    d1, d2 : float
        Displacements of ``xi1`` and ``xi2``.

    Returns
    -------
    ndarray, shape (n,)
        ``xi_m = sum_{l=0}^{m-2} xi_{m-l} d1**l / l! + d2 d1**(m-2) / (m-1)!`` for
        ``m >= 3``.
    """
    x = as_float_array(positions, "positions")
    if x.ndim != 1 or x.size < 3:
        raise ValueError(f"positions must have shape (n,) with n >= 3, got {x.shape}")
    out = x.copy()
    out[0] += d1
    out[1] += d2
    for m in range(3, x.size + 1):
        terms = [x[m - 1 - i] * d1**i / math.factorial(i) for i in range(m - 1)]
        terms.append(d2 * d1 ** (m - 2) / math.factorial(m - 1))
        out[m - 1] = math.fsum(terms)
    return out


def _durations(duration: ArrayLike, count: int) -> FloatArray:
    arr = as_float_array(duration, "duration")
    if arr.ndim == 0:
        arr = np.full(count, float(arr))
    if arr.shape != (count,):
        raise ValueError(f"duration must be a scalar or have shape ({count},), got {arr.shape}")
    if np.any(arr <= 0.0):
        raise ValueError("every duration must be positive")
    return arr


def _zero_coefficients(harmonics: int) -> dict[str, FloatArray]:
    return {k: np.zeros(harmonics + 1) for k in ("u1_cos", "u1_sin", "u2_cos", "u2_sin")}


def stage_amplitudes(
    start: ArrayLike,
    goal: ArrayLike,
    *,
    duration: ArrayLike = 1.0,
    u1_amplitude: float = 1.0,
    convention: Convention = "fixed_u1",
) -> tuple[HarmonicStage, ...]:
    """Stages that steer the first-order chain from ``start`` to ``goal``.

    Parameters
    ----------
    start, goal : array_like, shape (n,)
        Positions ``xi1..xin``, ``n >= 3``.
    duration : float or sequence of float, shape (n - 1,)
        Duration of stage 1 and period of stages ``3..n`` (in s); a scalar for all.
    u1_amplitude : float, default 1.0
        With ``convention="fixed_u1"``: the non-zero ``a`` of every sinusoidal
        stage; ``b`` is then ``delta q! w**(q+1) / (2 pi (a/2)**q)``.
    convention : {"fixed_u1", "balanced"}
        ``"balanced"``: ``abs(a) = abs(b)`` in every sinusoidal stage,
        ``a = (abs(delta) 2**q q! w**(q+1) / (2 pi))**(1/(q+1))``,
        ``b = sign(delta) a``.

    Returns
    -------
    tuple of HarmonicStage
        In order; stages with nothing to do are left out, so from a start equal
        to the goal the tuple is empty. Arrays have ``n - 1`` harmonics ``0..n-2``.
    """
    x0 = as_float_array(start, "start")
    if x0.ndim != 1 or x0.size < 3:
        raise ValueError(f"start must have shape (n,) with n >= 3, got {x0.shape}")
    n = x0.size
    xf = as_float_array(goal, "goal")
    if xf.shape != (n,):
        raise ValueError(f"goal must have shape ({n},), got {xf.shape}")
    if convention not in ("fixed_u1", "balanced"):
        raise ValueError(f"convention must be 'fixed_u1' or 'balanced', got {convention!r}")
    a_fixed = finite_float(u1_amplitude, "u1_amplitude")
    if convention == "fixed_u1" and a_fixed == 0.0:
        raise ValueError("u1_amplitude must be non-zero")
    times = _durations(duration, n - 1)
    stages: list[HarmonicStage] = []
    d1, d2 = float(xf[0] - x0[0]), float(xf[1] - x0[1])
    state = constant_stage_end(x0, d1, d2)
    if d1 != 0.0 or d2 != 0.0:
        coef = _zero_coefficients(n - 2)
        coef["u1_cos"][0] = d1 / times[0]
        coef["u2_cos"][0] = d2 / times[0]
        stages.append(HarmonicStage(1, float(times[0]), **coef))
    for j in range(3, n + 1):
        q = j - 2
        need = float(xf[j - 1] - state[j - 1])
        if need == 0.0:
            continue
        period = float(times[j - 2])
        w = 2.0 * math.pi / period
        gain = math.factorial(q) * w ** (q + 1) / (2.0 * math.pi)
        if convention == "fixed_u1":
            a = a_fixed
            b = need * gain / (0.5 * a) ** q
        else:
            a = (abs(need) * 2.0**q * gain) ** (1.0 / (q + 1))
            b = math.copysign(a, need)
        state = state + stage_shift(n, j, a, b, period)
        state[j - 1] = xf[j - 1]
        coef = _zero_coefficients(n - 2)
        coef["u1_sin"][1] = a
        coef["u2_cos"][q] = b
        stages.append(HarmonicStage(j, period, **coef))
    return tuple(stages)


def end_positions(start: ArrayLike, stages: Sequence[HarmonicStage]) -> FloatArray:
    """Exact end positions of stages of the form made by :func:`stage_amplitudes`.

    Parameters
    ----------
    start : array_like, shape (n,)
        Start positions.
    stages : sequence of HarmonicStage
        Stage 1 (constant inputs) and sinusoidal stages ``j`` (``u1 = a sin``,
        ``u2 = b cos((j-2) w tau)``), in any order and number.

    Returns
    -------
    ndarray, shape (n,)
    """
    x = as_float_array(start, "start").copy()
    n = x.size
    for st in stages:
        if st.stage == 1:
            x = constant_stage_end(x, st.u1_cos[0] * st.duration, st.u2_cos[0] * st.duration)
        else:
            x = x + stage_shift(n, st.stage, st.u1_sin[1], st.u2_cos[st.stage - 2], st.duration)
    return x
