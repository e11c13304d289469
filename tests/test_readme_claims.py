"""The figures quoted in README.md, recomputed: a claim there changes only with its test."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import chainedform as cf
from test_ocp import IPOPT_ENERGY_N400  # the stored IPOPT optimum, itself recomputed there

README = (Path(__file__).resolve().parent.parent / "README.md").read_text(encoding="utf-8")
PAPER = ([3.0, 0.5, 1.0], [0.0, 0.0, 0.0])


def _quoted(text: str) -> None:
    assert text in README, f"README no longer says {text!r}; update this test with it"


@pytest.mark.parametrize(
    ("options", "figure", "text"),
    [
        ({"sequence": "two_level", "total_duration": 4.0}, "energy", "16.8 (sinusoid)"),
        (
            {"sequence": "two_level", "total_duration": 4.0, "profile": "min_energy"},
            "energy",
            "10.2 (min_energy)",
        ),
        (
            {"sequence": "two_level", "max_input": (1, 1), "profile": "bang_bang"},
            "duration",
            "takes 5.44 s",
        ),
        ({"max_input": (1, 1), "profile": "bang_bang"}, "duration", "instead of 8.24 s"),
    ],
)
def test_state_switching_family_figures(options: dict[str, object], figure: str, text: str) -> None:
    _quoted(text)
    plan = cf.plan(*PAPER, **options)
    value = plan.energy() if figure == "energy" else plan.duration
    quoted = float(text.split()[-2] if text.endswith(" s") else text.split()[0])
    digits = len(str(quoted).split(".")[1])
    assert round(value, digits) == quoted


def test_min_energy_and_ipopt_figures() -> None:
    energy = cf.plan(*PAPER, method="min_energy", total_duration=4.0).energy()
    _quoted(f"{energy:.5f} on the paper's example against IPOPT's {IPOPT_ENERGY_N400:.5f}")


def test_paper_simulation_deviation() -> None:
    # README: "about 6e-11" and "(6.6e-11)"; DOP853 at rtol 1e-11 over four phases.
    _quoted("about 6e-11")
    _quoted("(6.6e-11)")
    dev = cf.simulate(cf.paper_example()).max_deviation
    assert dev is not None and 3e-11 < dev < 1e-10


def test_vehicle_resimulation_figure() -> None:
    # README: "`simulate_vehicle` ends within ~1e-12 of the goal" for the parking command.
    _quoted("ends within ~1e-12 of the")
    traj = cf.plan_vehicle(
        cf.Hovercraft(), [-1.5, 0.6, 0.0], [0.0, 0.0, 0.0], phase_duration=2.0, switch_value=-0.5
    )
    sim = cf.simulate_vehicle(traj)
    end = np.asarray(sim.final_state)
    assert np.max(np.abs(end)) < 1e-11


def test_min_time_figure() -> None:
    # The shortest motion of the paper's problem under abs(u1), abs(u2) <= 1, against the
    # OCP's minimum time (IPOPT, N = 200, best of several starts).
    _quoted("3.6303 s on the paper's problem with `U = (1, 1)`")
    _quoted("against the OCP's 3.6304 s")
    plan = cf.plan(*PAPER, method="min_time", max_input=(1.0, 1.0))
    assert round(plan.duration, 4) == 3.6303
    assert np.all(plan.peak_inputs() <= 1.0 + 1e-9)
