"""Bridges to the tools you already use: python-control, CasADi, pandas and SciPy.

Each bridge imports its library only when called and, if it is missing, raises an
``ImportError`` naming the extra to install:

- :func:`to_control` (``pip install 'chainedform[control]'``): a chained form, or a
  vehicle's physical model, as a python-control ``NonlinearIOSystem``;
- :func:`plan_response` (``[control]``): a plan's exact states and inputs as a
  ``control.TimeResponseData``;
- :func:`input_function` (no extra): a plan's inputs as a vectorised ``u(t)`` for
  :func:`scipy.integrate.solve_ivp` and ``control.input_output_response``;
- :func:`to_casadi` (``[ocp]``): the dynamics as a ``casadi.Function`` for your own
  optimal-control problems;
- :func:`to_dataframe` (``[dataframe]``): a plan's exact states and inputs as a
  ``pandas.DataFrame``.

States are labelled with :attr:`chainedform.ChainedForm.state_labels`
(``xi1, xi2, xi3, xi1', xi2', xi3'`` for the paper's system) and inputs ``u1, u2``.
"""

from ._casadi import to_casadi
from ._control import plan_response, to_control
from ._inputs import InputFunction, input_function
from ._pandas import to_dataframe

__all__ = [
    "InputFunction",
    "input_function",
    "plan_response",
    "to_casadi",
    "to_control",
    "to_dataframe",
]
