"""The chained-form dynamics as a CasADi function, for your own optimal-control problems."""

from __future__ import annotations

from typing import Any

from ..model import ChainedForm
from ._extras import require

__all__ = ["to_casadi"]


def to_casadi(model: ChainedForm, *, symbol: str = "SX") -> Any:
    """The dynamics ``zdot = f(z, u)`` of a chained form as a ``casadi.Function``.

    The same right-hand side as :meth:`chainedform.ChainedForm.rhs`:
    ``xi1^(k) = u1``, ``xi2^(k) = u2``, ``xi_j^(k) = xi_{j-1} u1``, in the
    model's derivative-major state order.

    Parameters
    ----------
    model : ChainedForm
        The chained form.
    symbol : {"SX", "MX"}, keyword-only
        CasADi symbol type of the function's body.

    Returns
    -------
    casadi.Function
        ``f(z, u) -> zdot`` named ``"f"``, inputs ``z`` (``n_states x 1``) and
        ``u`` (``2 x 1``), output ``zdot`` (``n_states x 1``). It accepts symbols,
        so ``f(Z[:, i], U[:, i])`` builds constraints; ``f.map(N)`` evaluates
        ``N`` columns at once.

    Raises
    ------
    ImportError
        Without CasADi (``pip install 'chainedform[ocp]'``).
    TypeError
        If ``model`` is not a :class:`~chainedform.ChainedForm`.
    """
    if not isinstance(model, ChainedForm):
        raise TypeError(f"to_casadi: model must be a ChainedForm, got {type(model).__name__}")
    if symbol not in ("SX", "MX"):
        raise ValueError(f"to_casadi: symbol must be 'SX' or 'MX', got {symbol!r}")
    ca = require("casadi", library="CasADi", extra="ocp", needed_by="to_casadi")
    sym = getattr(ca, symbol).sym
    n, n_states = model.length, model.n_states
    z = sym("z", n_states)
    u = sym("u", 2)
    # Derivative-major layout: the first n_states - n rates are the higher states.
    rates = [z[i] for i in range(n, n_states)]
    rates += [u[0], u[1]] + [z[j - 1] * u[0] for j in range(2, n)]
    zdot = ca.vertcat(*rates)
    return ca.Function("f", [z, u], [zdot], ["z", "u"], ["zdot"])
