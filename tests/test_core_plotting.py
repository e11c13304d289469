"""Plots return their artists and never show."""

from __future__ import annotations

import matplotlib.pyplot as plt
import pytest

import chainedform as cf


@pytest.fixture(autouse=True)
def _close() -> None:
    yield
    plt.close("all")


def test_time_series_panels_switches_and_labels(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(plt, "show", lambda *a, **k: pytest.fail("show() called"))
    plan = cf.paper_example()
    art = cf.plot_time_series(plan)
    assert len(art["axes"]) == 8 and len(art["lines"]) == 8
    assert len(art["switches"]) == 8 * 3  # three switching times on every panel
    assert [t.get_text() for t in art["labels"][::2]] == ["1: u2", "2: u1", "3: u2", "4: u1"]
    y = art["lines"][0].get_ydata()
    assert y[0] == pytest.approx(3.0) and y[-1] == pytest.approx(0.0, abs=1e-12)


def test_time_series_on_given_axes() -> None:
    fig, axes = plt.subplots(2, 4)
    art = cf.plot_time_series(cf.paper_example(), axes=axes)
    assert art["figure"] is fig
    with pytest.raises(ValueError, match="8 Axes"):
        cf.plot_time_series(cf.paper_example(), axes=axes[0])


def test_path_plot() -> None:
    _, ax = plt.subplots()
    art = cf.plot_path(cf.paper_example(), ax=ax)
    assert art["axes"] is ax
    assert len(art["path"].get_segments()) > 100
    assert art["colorbar"] is not None
    xs, ys = art["switches"].get_data()
    assert list(xs) == pytest.approx([3, 2, 2]) and list(ys) == pytest.approx([1, 0, 0], abs=1e-14)
