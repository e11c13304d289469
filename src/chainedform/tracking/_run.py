"""Private: one closed-loop run, from one restart of the integration to the next.

:func:`.closed_loop.simulate_closed_loop` validates its arguments and drives a
:class:`Run`: the run integrates the plant between the cuts of the reference, the
controller samples and the disturbance draws, records the output and replans when
the supervisor asks.
"""

from __future__ import annotations

import bisect
import itertools
import math
from typing import Any

import numpy as np

from .._validation import FloatArray
from ..errors import ChartError
from .controller import Controller, ControllerDesign
from .plant import Plant
from .reference import Reference
from .replan import Supervisor

__all__ = ["Run"]

#: Relative time below which two event times are merged.
_TIME_RTOL = 1e-12


def _merge(times: list[float]) -> list[float]:
    out: list[float] = []
    for v in sorted(times):
        if not out or v - out[-1] > _TIME_RTOL * max(1.0, abs(v)):
            out.append(v)
    return out


def _near(value: float, times: list[float]) -> bool:
    """Whether ``value`` is one of ``times`` (sorted) up to the merging tolerance."""
    k = bisect.bisect_left(times, value - _TIME_RTOL * max(1.0, abs(value)))
    return k < len(times) and abs(times[k] - value) <= _TIME_RTOL * max(1.0, abs(value))


def _grid(start: float, end: float, step: float, origin: float) -> list[float]:
    """Multiples ``origin + k step`` strictly inside ``(start, end)``."""
    if not math.isfinite(step):
        return []
    k0 = math.floor((start - origin) / step) + 1
    k1 = math.ceil((end - origin) / step) - 1
    return [origin + k * step for k in range(k0, k1 + 1) if start < origin + k * step < end]


class Run:
    """State of one simulation of :func:`.closed_loop.simulate_closed_loop`: the current
    reference and controller, the random streams and the recorded output."""

    def __init__(
        self,
        reference: Reference,
        design: ControllerDesign,
        plant: Plant,
        supervisor: Supervisor | None,
        sample_time: float | None,
        seed: Any,
        output_step: float,
        solver: str,
        rtol: float,
        atol: float,
    ) -> None:
        self.design = design
        self.plant = plant
        self.supervisor = supervisor
        self.sample_time = sample_time
        noise_seed, force_seed = np.random.SeedSequence(seed).spawn(2)
        self.noise_rng = np.random.default_rng(noise_seed)
        self.force_rng = np.random.default_rng(force_seed)
        self.output_step = output_step
        self.solver, self.rtol, self.atol = solver, rtol, atol
        self.origin = reference.t0
        self.references = [reference]
        self.controller: Controller = design.build(reference)
        self.goal = plant.to_plant(reference.goal)
        self.hold = np.zeros(2)
        self.random_force: FloatArray | None = None
        self.next_draw = reference.t0
        self.n_rhs = 0
        self.out_t: list[FloatArray] = []
        self.out_x: list[FloatArray] = []
        self.out_f: list[FloatArray] = []
        self.out_r: list[FloatArray] = []

    @property
    def reference(self) -> Reference:
        return self.references[-1]

    # ---------------------------------------------------------------- sensing
    def measure(self, x: FloatArray) -> FloatArray:
        noise = self.plant.noise
        if not np.any(noise):
            return np.array(x)
        return x + noise * self.noise_rng.standard_normal(x.shape[0])

    def reference_state(self, t: Any, piece: int | None) -> FloatArray:
        return self.plant.to_plant(self.reference.chained(t, piece)[0])

    def command(self, t: Any, x: FloatArray, piece: int) -> FloatArray:
        ctrl = self.controller
        if self.sample_time is None:
            return ctrl.inputs(t, x, piece)
        return ctrl.saturate(ctrl.feedforward(t, piece) + self.hold)

    def draw_force(self, a: float) -> None:
        plant = self.plant
        if not np.any(plant.force_std):
            return
        step = plant.perturbation.force_interval
        while a >= self.next_draw - _TIME_RTOL * max(1.0, abs(a)):
            self.random_force = plant.force_std * self.force_rng.standard_normal(
                plant.force_std.shape[0]
            )
            self.next_draw += step

    # -------------------------------------------------------------- recording
    def record(self, t: FloatArray, x: FloatArray, piece: int) -> None:
        self.out_t.append(t)
        self.out_x.append(x)
        self.out_f.append(self.command(t, x, piece))
        self.out_r.append(self.reference_state(t, piece))

    # --------------------------------------------------------------- tracking
    def track(self, t: float, x: FloatArray) -> tuple[float, FloatArray, str | None, str]:
        """Integrate along the current reference from ``t``.

        Returns ``(t, x, outcome, detail)`` with outcome None (reached the end),
        ``"switch"``/``"threshold"`` (a replan is due), or a stop reason.
        """
        ref, plant, sup = self.reference, self.plant, self.supervisor
        end = ref.t_end
        points = [t, end, *(c for c in ref.cuts if t < c < end)]
        switches: list[float] = []
        if sup is not None and sup.budget_left:
            switches = [float(s) for s in sup.switch_times(ref) if t < s < end]
            points.extend(switches)
        samples: list[float] = []
        if self.sample_time is not None:
            samples = [t, *_grid(t, end, self.sample_time, self.origin)]  # measured at once
            points.extend(samples)
        if np.any(plant.force_std) and t < plant.force_end:
            points.extend(
                _grid(t, min(end, plant.force_end), plant.perturbation.force_interval, self.origin)
            )
        if t < plant.force_end < end:
            points.append(plant.force_end)
        grid = _merge(points)
        threshold = sup.threshold if sup is not None else None
        for a, b in itertools.pairwise(grid):
            if b <= a:
                continue
            piece = ref.piece_index(0.5 * (a + b))
            armed = threshold is not None and sup is not None and sup.budget_left
            try:
                if self.sample_time is not None and _near(a, samples):
                    y = self.measure(x)
                    if armed and self._error(a, y, piece) > threshold:  # type: ignore[operator]
                        return a, x, "threshold", ""
                    self.hold = self.controller.inputs(a, y, piece) - self.controller.feedforward(
                        a, piece
                    )
                elif self.sample_time is None and armed:
                    if self._error(a, x, piece) > threshold:  # type: ignore[operator]
                        return a, x, "threshold", ""
            except ChartError as exc:
                return a, x, "left_chart", f"at t = {a:.6g} s: {exc}"
            self.draw_force(a)
            w = plant.force_at(a, self.random_force)
            result = self._integrate(a, b, x, piece, w, threshold if armed else None)
            if isinstance(result, str):
                return a, x, *self._failure(result)
            t_stop, x, fired = result
            if fired:
                return t_stop, x, "threshold", ""
            if _near(b, switches):
                return b, x, "switch", ""
        return end, x, None, ""

    @staticmethod
    def _failure(text: str) -> tuple[str, str]:
        kind, _, detail = text.partition(":")
        return kind, detail.strip()

    def _error(self, t: float, y: FloatArray, piece: int) -> float:
        return float(np.max(np.abs(y - self.reference_state(t, piece))))

    def _integrate(
        self,
        a: float,
        b: float,
        x: FloatArray,
        piece: int,
        w: FloatArray | None,
        threshold: float | None,
    ) -> tuple[float, FloatArray, bool] | str:
        from scipy.integrate import solve_ivp

        plant = self.plant

        def rhs(t: float, state: FloatArray) -> FloatArray:
            return plant.rhs(state, self.command(t, state, piece), w)

        events = None
        if threshold is not None and self.sample_time is None:

            def crossing(t: float, state: FloatArray) -> float:
                return self._error(t, state, piece) - threshold

            crossing.terminal = True  # type: ignore[attr-defined]
            crossing.direction = 1.0  # type: ignore[attr-defined]
            events = [crossing]
        t_eval = np.array([*_grid(a, b, self.output_step, self.origin), b])
        try:
            sol = solve_ivp(
                rhs,
                (a, b),
                x,
                method=self.solver,
                t_eval=t_eval,
                rtol=self.rtol,
                atol=self.atol,
                events=events,
            )
        except ChartError as exc:
            return f"left_chart: between t = {a:.6g} and {b:.6g} s: {exc}"
        except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
            return f"integration_failed: on [{a:.6g}, {b:.6g}] s: {exc}"
        self.n_rhs += int(sol.nfev)
        if sol.status == -1 or not np.all(np.isfinite(sol.y[:, -1])):
            return f"integration_failed: on [{a:.6g}, {b:.6g}] s: {sol.message}"
        fired = sol.status == 1
        times, states = sol.t, sol.y.T
        if fired:  # the run goes on from the crossing
            times = np.append(times, sol.t_events[0][0])
            states = np.vstack([states, sol.y_events[0][0]])
        try:
            self.record(times, states, piece)
        except ChartError as exc:
            return f"left_chart: between t = {a:.6g} and {b:.6g} s: {exc}"
        return float(times[-1]), np.array(states[-1]), fired

    # ------------------------------------------------------------- replanning
    def replan(
        self, t: float, x: FloatArray, trigger: str, error: float, y: FloatArray
    ) -> str | None:
        """Replan and switch to the new reference; a stop reason on failure."""
        sup = self.supervisor
        assert sup is not None
        remaining = max(0.0, self.reference.t_end - t)
        try:
            new = sup.replan(t, trigger, error, y, remaining)
        except ChartError:
            return "left_chart"
        if new is None:
            return "replanning_failed"
        self.references.append(new)
        self.controller = self.design.build(new)
        return None
