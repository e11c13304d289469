"""Finite-horizon time-varying LQR about a plan.

Minimising ``integral (e' Q e + v' R v) dt + e(T)' Q_f e(T)`` for the deviation
``e = z - z_ref(t)`` and input correction ``v = u - u_ref(t)`` of the
linearisation ``e' = A(t) e + B(t) v`` gives ``v = -K(t) e`` with
``K = R^-1 B' P`` and the Riccati equation, integrated backwards from
``P(T) = Q_f``::

    -P' = A' P + P A - P B R^-1 B' P + Q

``solve_ivp`` is restarted at every cut of the reference (switches and input
jumps inside segments), where ``A`` and ``B`` jump; ``P`` is continuous and is
kept as the integrator's dense output on each piece, so ``K(t)`` is available at
any time. Weights are validated once (:func:`weight_matrix`): ``Q`` and ``Q_f``
symmetric positive semidefinite, ``R`` symmetric positive definite.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray, as_float_array, positive_float
from ..errors import SolverError
from ..plans import Plan
from ..vehicles import VehicleTrajectory
from .linearize import check_coordinates, jacobians_unchecked, vehicle_jacobians
from .reference import Reference

__all__ = [
    "IVP_METHODS",
    "MAX_DEGREE",
    "ChebyshevTable",
    "Gains",
    "WeightSpec",
    "check_method",
    "check_weight",
    "tvlqr_gains",
    "weight_matrix",
]

#: A weight as given: a number (times identity), a diagonal, or a full matrix.
WeightSpec = float | FloatArray

#: Relative tolerance on the symmetry of a weight matrix.
SYMMETRY_RTOL = 1e-10

#: The ``solve_ivp`` methods accepted for the Riccati and plant integrations.
IVP_METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")

#: Largest degree of the Chebyshev series that stores ``P`` on one piece.
MAX_DEGREE = 512


def check_weight(value: Any, name: str, *, definite: bool) -> WeightSpec:
    """Validate a weight given as a number, a diagonal ``(n,)`` or a matrix ``(n, n)``.

    Parameters
    ----------
    value : float or array_like
        The weight.
    name : str
        Argument name for messages (``"Q"``, ``"R"``, ``"Qf"``).
    definite : bool
        Require positive definiteness (``R``); otherwise semidefiniteness.

    Returns
    -------
    float or ndarray
        A float, a diagonal (1-D) or a symmetric matrix (2-D), read-only.

    Raises
    ------
    ValueError
        Non-finite, wrong rank, not square, not symmetric, or indefinite.
    TypeError
        Not numbers.
    """
    arr = as_float_array(value, name)
    need = "positive definite" if definite else "positive semidefinite"
    if arr.ndim == 0:
        v = float(arr)
        if v < 0.0 or (definite and v == 0.0):
            raise ValueError(
                f"{name} must be {need}: a number {'> 0' if definite else '>= 0'} "
                f"(times the identity), got {v!r}"
            )
        return v
    if arr.ndim == 1:
        if (arr < 0.0).any() or (definite and (arr == 0.0).any()):
            raise ValueError(
                f"{name} must be {need}: its diagonal entries must be "
                f"{'> 0' if definite else '>= 0'}, got {arr.tolist()}"
            )
        out = np.array(arr)
        out.setflags(write=False)
        return out
    if arr.ndim != 2 or arr.shape[0] != arr.shape[1]:
        raise ValueError(
            f"{name} must be a number, a diagonal (n,) or a square matrix (n, n), got shape "
            f"{arr.shape}"
        )
    scale = max(1.0, float(np.abs(arr).max()))
    asym = float(np.abs(arr - arr.T).max())
    if asym > SYMMETRY_RTOL * scale:
        raise ValueError(
            f"{name} must be symmetric, but {name} - {name}.T has entries up to {asym:.3g}; "
            f"give ({name} + {name}.T) / 2"
        )
    sym = 0.5 * (arr + arr.T)
    low = float(np.linalg.eigvalsh(sym).min())
    if low < -SYMMETRY_RTOL * scale or (definite and low <= 0.0):
        raise ValueError(f"{name} must be {need}, but its smallest eigenvalue is {low:.6g}")
    sym.setflags(write=False)
    return sym


def check_method(method: object, name: str = "method") -> str:
    """``method`` if it is a ``solve_ivp`` method name; ``ValueError`` naming ``name``."""
    if method not in IVP_METHODS:
        raise ValueError(f"{name} must be one of {', '.join(IVP_METHODS)}, got {method!r}")
    return str(method)


def weight_matrix(spec: WeightSpec, n: int, name: str) -> FloatArray:
    """The ``(n, n)`` matrix of a validated weight; ``ValueError`` naming it on a size mismatch."""
    if isinstance(spec, float):
        return spec * np.eye(n)
    if spec.ndim == 1:
        if spec.shape[0] != n:
            raise ValueError(
                f"{name} has {spec.shape[0]} diagonal entries but the tracked system has {n} "
                f"{'inputs' if name == 'R' else 'states'}"
            )
        return np.diag(spec)
    if spec.shape != (n, n):
        raise ValueError(f"{name} has shape {spec.shape} but the tracked system needs ({n}, {n})")
    return np.array(spec)


@dataclass(frozen=True, eq=False)
class ChebyshevTable:
    """``P`` on one piece as a Chebyshev series in time (smooth, so integrators
    driven by ``K(t)`` are not slowed down by kinks).

    Parameters
    ----------
    a, b : float
        The piece's interval in s.
    coefficients : ndarray, shape (d + 1, n, n)
        Chebyshev coefficients of ``P`` in ``x = (2 t - a - b) / (b - a)``.
    """

    a: float
    b: float
    coefficients: FloatArray

    def at(self, t: float) -> FloatArray:
        """``P(t)``, shape ``(n, n)``, at one time (clamped to ``[a, b]``)."""
        x = min(max((2.0 * t - self.a - self.b) / (self.b - self.a), -1.0), 1.0)
        c = self.coefficients
        basis = np.cos(np.arange(c.shape[0]) * math.acos(x))
        return (basis @ c.reshape(c.shape[0], -1)).reshape(c.shape[1:])

    def many(self, t: FloatArray) -> FloatArray:
        """``P`` at times ``t`` of shape ``(k,)``: shape ``(k, n, n)``."""
        x = np.clip((2.0 * t - self.a - self.b) / (self.b - self.a), -1.0, 1.0)
        basis = np.cos(np.arccos(x)[:, None] * np.arange(self.coefficients.shape[0]))
        return np.tensordot(basis, self.coefficients, axes=1)


def fit_chebyshev(
    solution: Callable[[FloatArray], FloatArray], a: float, b: float, n: int, tol: float
) -> ChebyshevTable:
    """Chebyshev series of a dense solution ``P(t)`` on ``[a, b]`` within ``tol``.

    The degree doubles from 16 until the series matches the solution within
    ``tol * max(1, max abs(P))`` at the midpoints between the interpolation nodes
    (at most :data:`MAX_DEGREE`; the last fit is kept).
    """
    from scipy.fft import dct

    mid, half = 0.5 * (a + b), 0.5 * (b - a)
    degree = 16
    while True:
        k = np.arange(degree + 1)
        x = np.cos(np.pi * (k + 0.5) / (degree + 1))  # Chebyshev points of the first kind
        values = np.asarray(solution(mid + half * x), dtype=np.float64).T  # (d + 1, n * n)
        coefficients = dct(values, type=2, axis=0) / (degree + 1)  # interpolation at the nodes
        coefficients[0] *= 0.5
        between = np.cos(np.pi * (k[:-1] + 1.0) / (degree + 1))
        check = np.asarray(solution(mid + half * between), dtype=np.float64).T
        fitted = np.cos(np.arccos(between)[:, None] * k) @ coefficients
        scale = max(1.0, float(np.abs(values).max()))
        if float(np.abs(fitted - check).max()) <= tol * scale or degree >= MAX_DEGREE:
            break
        degree *= 2
    coefficients = coefficients.reshape(degree + 1, n, n)
    coefficients = 0.5 * (coefficients + np.swapaxes(coefficients, -1, -2))
    return ChebyshevTable(a, b, coefficients)


@dataclass(frozen=True, eq=False)
class Gains:
    """The solution of the Riccati equation along a reference.

    Attributes
    ----------
    reference : Reference
        The tracked reference.
    coordinates : {"chained", "physical"}
        Coordinates of the deviations ``e`` and corrections ``v``.
    Q, R, Qf : ndarray
        The weights, ``(n, n)``, ``(2, 2)``, ``(n, n)``.
    n_rhs : int
        Riccati right-hand-side evaluations.
    """

    reference: Reference
    coordinates: str
    Q: FloatArray
    R: FloatArray
    Qf: FloatArray
    n_rhs: int
    _tables: tuple[ChebyshevTable, ...]
    _r_inv: FloatArray

    @property
    def n_states(self) -> int:
        """Dimension ``n`` of the deviation."""
        return int(self.Q.shape[0])

    def riccati(self, t: ArrayLike, piece: int | None = None) -> FloatArray:
        """``P(t)`` at global times ``t`` (s): shape ``t.shape + (n, n)``, symmetric.

        ``piece`` evaluates every time on that piece of the reference (its left
        limit at its end); by default the piece containing each time.
        """
        ref = self.reference
        n = self.n_states
        if not self._tables:
            return np.broadcast_to(self.Qf, (*np.shape(t), n, n)).copy()
        if isinstance(t, float):  # one time: the integrator's path
            return self._tables[ref.piece_index(t) if piece is None else piece].at(t)
        times = np.asarray(t, dtype=np.float64)
        flat = times.reshape(-1)
        out = np.empty((flat.size, n, n))
        if piece is None:
            idx = np.array([ref.piece_index(float(v)) for v in flat], dtype=int)
        else:
            idx = np.full(flat.size, piece)
        for k in np.unique(idx):
            mask = idx == k
            out[mask] = self._tables[int(k)].many(flat[mask])
        return out.reshape(*times.shape, n, n)

    def gain(self, t: ArrayLike, piece: int | None = None) -> FloatArray:
        """``K(t) = R^-1 B(t)' P(t)`` at global times ``t`` (s): shape ``t.shape + (2, n)``.

        ``piece`` selects the piece whose ``B`` and ``P`` are used (its left limit at
        its end); by default the piece containing each time.
        """
        _, b = jacobians_at(self.reference, self.coordinates, t, piece)
        return self.R_inv @ np.swapaxes(b, -1, -2) @ self.riccati(t, piece)

    @property
    def R_inv(self) -> FloatArray:
        """``R^-1``, shape ``(2, 2)``."""
        return self._r_inv


def jacobians_at(
    reference: Reference, coordinates: str, t: ArrayLike, piece: int | None = None
) -> tuple[FloatArray, FloatArray]:
    """``A``, ``B`` of the reference at global times ``t``, in the given coordinates.

    Returns shapes ``t.shape + (n, n)`` and ``t.shape + (n, 2)``.
    """
    z, u = reference.chained(t, piece)
    if coordinates == "chained":
        return jacobians_unchecked(reference.model, z, u)
    vehicle = reference.vehicle
    assert vehicle is not None
    return vehicle_jacobians(vehicle, vehicle.from_chained(z), vehicle.inputs_from_chained(z, u))


def tvlqr_gains(
    target: Plan | VehicleTrajectory | Reference,
    *,
    Q: Any = 100.0,
    R: Any = 1.0,
    Qf: Any = None,
    coordinates: str = "chained",
    rtol: float = 1e-5,
    atol: float = 1e-7,
    method: str = "RK45",
) -> Gains:
    """Solve the finite-horizon Riccati equation along a plan.

    Parameters
    ----------
    target : Plan, VehicleTrajectory or Reference
        What to track (a plan or trajectory starts at its own ``t0``).
    Q : float or array_like, shape (n,) or (n, n)
        State weight (times the identity, a diagonal, or a matrix), symmetric
        positive semidefinite; ``n`` is the number of chained or physical states.
    R : float or array_like, shape (2,) or (2, 2)
        Input weight, symmetric positive definite.
    Qf : float or array_like, optional
        Terminal weight ``P(T)``, symmetric positive semidefinite; default ``Q``.
    coordinates : {"chained", "physical"}
        Deviation coordinates: the chained form (exact Jacobians; the controller
        maps its chained input to the vehicle through the vehicle's exact map), or
        the vehicle's physical states and inputs (Jacobians by central differences).
    rtol, atol : float
        ``solve_ivp`` tolerances of the backward integration.
    method : str
        ``solve_ivp`` method (``"Radau"`` for very stiff weights).

    Returns
    -------
    Gains

    Raises
    ------
    ValueError, TypeError
        Bad weights (naming ``Q``, ``R`` or ``Qf``), shapes, or coordinates.
    SolverError
        If the backward integration fails or ``P`` stops being finite.
    """
    from scipy.integrate import solve_ivp

    ref = Reference.of(target, target.t0 if isinstance(target, (Plan, VehicleTrajectory)) else 0.0)
    coordinates = check_coordinates(coordinates, ref)
    rtol = positive_float(rtol, "rtol")
    atol = positive_float(atol, "atol")
    method = check_method(method)
    n = ref.model.n_states
    if coordinates == "physical":
        assert ref.vehicle is not None
        n = len(ref.vehicle.state_names)
    q = weight_matrix(check_weight(Q, "Q", definite=False), n, "Q")
    r = weight_matrix(check_weight(R, "R", definite=True), 2, "R")
    qf = q if Qf is None else weight_matrix(check_weight(Qf, "Qf", definite=False), n, "Qf")
    r_inv = np.asarray(np.linalg.inv(r), dtype=np.float64)
    cuts = ref.cuts
    p_end = np.array(qf, dtype=np.float64)
    tables: list[ChebyshevTable] = [None] * ref.n_pieces  # type: ignore[list-item]
    n_rhs = 0
    for k in range(ref.n_pieces - 1, -1, -1):
        a, b = float(cuts[k]), float(cuts[k + 1])

        def rhs(t: float, p_flat: FloatArray, _k: int = k) -> FloatArray:
            am, bm = jacobians_at(ref, coordinates, t, _k)
            p = p_flat.reshape(n, n)
            pb = p @ bm
            dp = -(am.T @ p + p @ am - pb @ r_inv @ pb.T + q)
            return dp.ravel()

        if b <= a:  # a degenerate piece (zero duration): P passes through unchanged
            tables[k] = ChebyshevTable(a, a + 1.0, p_end[None, :, :].copy())
            continue
        try:
            with np.errstate(over="raise", invalid="raise", divide="raise"):
                sol = solve_ivp(
                    rhs, (b, a), p_end.ravel(), method=method, rtol=rtol, atol=atol,
                    dense_output=True,
                )  # fmt: skip
        except (ValueError, np.linalg.LinAlgError, FloatingPointError) as exc:
            raise SolverError(f"the Riccati solve failed on [{a:g}, {b:g}] s: {exc}") from exc
        n_rhs += int(sol.nfev)
        if not sol.success:
            raise SolverError(
                f"the Riccati solve ({method}) failed on [{a:g}, {b:g}] s: {sol.message}; "
                "try method='Radau', a larger R or a smaller Q"
            )
        if not np.all(np.isfinite(sol.y)):
            raise SolverError(
                f"the Riccati solution is not finite on [{a:g}, {b:g}] s; try a larger R or a "
                "smaller Q"
            )
        tables[k] = fit_chebyshev(sol.sol, a, b, n, max(10.0 * rtol, 1e-9))
        p_end = np.array(sol.y[:, -1]).reshape(n, n)
    return Gains(ref, coordinates, q, r, qf, n_rhs, tuple(tables), r_inv)
