"""``import chainedform`` is light: heavy libraries load only where they are used."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

# Modules that a bare ``import chainedform`` must not load (each costs 0.05-0.3 s or is an
# optional extra).
HEAVY = (
    "matplotlib",
    "scipy.optimize",
    "scipy.integrate",
    "PIL",
    "casadi",
    "dask",
    "distributed",
    "pandas",
    "control",
)

_PROBE = """
import json, sys, time
t0 = time.perf_counter()
import chainedform
elapsed = time.perf_counter() - t0
print(json.dumps({"elapsed": elapsed, "loaded": [m for m in %r if m in sys.modules]}))
"""


def _probe() -> dict[str, object]:
    out = subprocess.run(
        [sys.executable, "-c", _PROBE % (HEAVY,)],
        check=True,
        capture_output=True,
        text=True,
        timeout=60,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_import_loads_no_heavy_module() -> None:
    result = _probe()
    assert result["loaded"] == [], f"import chainedform loaded {result['loaded']}"


def test_import_is_fast() -> None:
    # Here about 0.15 s; the bound is loose (0.5 s, best of three) because the test machine
    # is shared and a cold file cache can double a single run.
    best = min(float(_probe()["elapsed"]) for _ in range(3))  # type: ignore[arg-type]
    assert best < 0.5, f"import chainedform took {best:.3f} s"


@pytest.mark.parametrize(
    "name", ["simulate", "plot_path", "plot_time_series", "Hovercraft", "plan_vehicle"]
)
def test_lazy_names_resolve(name: str) -> None:
    import chainedform as cf

    assert name in cf.__all__
    assert callable(getattr(cf, name))


def test_every_public_name_resolves() -> None:
    import chainedform as cf

    missing = [n for n in cf.__all__ if not hasattr(cf, n)]
    assert missing == []
    assert set(cf.__all__) <= set(dir(cf))
    assert isinstance(cf.__version__, str)
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        cf.nonexistent  # noqa: B018
