"""Reproduce the paper's example, check it against integration, and draw it.

Run from this folder: ``python paper_example.py`` (writes ``out/``).
"""

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import chainedform as cf

out = Path("out")
out.mkdir(exist_ok=True)

plan = cf.plan([3, 0.5, 1], [0, 0, 0], method="state_switching", switch_value=1.0)
print(plan)
for seg in plan.segments:
    print(
        f"  u{seg.input}: t = {seg.start:g}..{seg.end:g} s, D = {seg.displacement:+g}, "
        f"a = {seg.amplitude:+.6f}"
    )
print(f"energy {plan.energy():.6f} (paper: 2 pi^2 * 6.25 = {2 * np.pi**2 * 6.25:.6f})")

sim = cf.simulate(plan)
print(f"simulator vs closed form: max deviation {sim.max_deviation:.2e}")
assert sim.max_deviation is not None and sim.max_deviation < 1e-8

fig, axes = plt.subplots(1, 2, figsize=(11, 4), layout="constrained")
cf.plot_path(plan, ax=axes[0])
axes[1].plot(sim.t, sim.states[:, :3] - plan.states(sim.t)[:, :3])
axes[1].set(xlabel="t [s]", ylabel="integrated - exact", title="independent check")
fig.savefig(out / "paper_path.png", dpi=100)

cf.save_plan(plan, out / "paper_plan.json")
cf.write_csv(plan, out / "paper_plan.csv")
print("wrote", sorted(p.name for p in out.iterdir() if p.name.startswith("paper")))
