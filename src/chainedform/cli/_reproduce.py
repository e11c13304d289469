"""``chainedform reproduce``: the paper's example, its figure, and the check."""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["TOLERANCE", "register"]

#: Largest accepted difference between our values and the paper's.
TOLERANCE = 1e-9


def register(sub: Any) -> None:
    p = sub.add_parser("reproduce", help="reproduce the paper's numerical example and its figure")
    p.add_argument("--out", default="paper_example.png", help="figure file (default %(default)s)")
    p.add_argument("--path-out", default=None, help="also write the (xi1, xi3) path figure here")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ._common import FIGURE_SUFFIXES, check_outputs

    check_outputs(
        [("--out", args.out, FIGURE_SUFFIXES), ("--path-out", args.path_out, FIGURE_SUFFIXES)]
    )
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..paper import compare_with_paper, paper_example
    from ..plotting import plot_path, plot_time_series
    from ._common import format_table

    plan = paper_example()
    rows = compare_with_paper(plan)
    table = [
        (
            r.quantity,
            r.ours,
            r.paper,
            f"{r.difference:.2e}",
            "ok" if r.difference <= TOLERANCE else "MISMATCH",
        )
        for r in rows
    ]
    print("Ito, state-switching control: numerical example, z(0) = (3, 0.5, 1, 0, 0, 0) -> 0")
    print(format_table(("quantity", "ours", "paper", "|diff|", "check"), table))
    art = plot_time_series(plan)
    art["figure"].suptitle("State-switching plan of the paper's example (Ito, Fig. 1)")
    art["figure"].savefig(args.out, dpi=120)
    plt.close(art["figure"])
    print(f"figure written to {args.out}")
    if args.path_out:
        path_art = plot_path(plan)
        path_art["axes"].figure.savefig(args.path_out, dpi=120)
        plt.close(path_art["axes"].figure)
        print(f"path figure written to {args.path_out}")
    bad = [r for r in rows if r.difference > TOLERANCE]
    if bad:
        print(f"FAILED: {len(bad)} value(s) differ from the paper by more than {TOLERANCE:g}")
        return 1
    print(f"all {len(rows)} values match the paper within {TOLERANCE:g}")
    return 0
