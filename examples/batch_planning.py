"""Plan 100,000 random problems at once and check a few against the scalar planner.

Run from this folder: ``python batch_planning.py``.
"""

import time

import numpy as np

import chainedform as cf

rng = np.random.default_rng(0)
start = rng.uniform(-10, 10, size=(100_000, 3))
goal = rng.uniform(-10, 10, size=(100_000, 3))

t0 = time.perf_counter()
batch = cf.plan(start, goal, switch_value=1.0, phase_duration=0.5)
elapsed = time.perf_counter() - t0
print(f"planned {len(batch):,} problems in {elapsed * 1e3:.1f} ms")

end_error = np.max(np.abs(batch.final_state - np.column_stack([goal, np.zeros_like(goal)])))
print(f"largest end error over the batch: {end_error:.2e}")
assert end_error < 1e-9 * 40

for i in (0, 17, 99_999):
    single = cf.plan(start[i], goal[i], switch_value=1.0, phase_duration=0.5)
    assert np.allclose(batch[i].final_state, single.final_state, atol=1e-12)
print("batch[i] equals the scalar plan for the problems checked")
print("median energy", float(np.median(batch.energy())))
