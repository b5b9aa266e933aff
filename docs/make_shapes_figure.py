"""Draw the free prolate and oblate vesicles at v = 0.6-0.9 (docs/img/free_shapes.png).

python docs/make_shapes_figure.py
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from vesicle.model.dynamics import Problem
from vesicle.model.shapes import spheroid
from vesicle.solvers.integrators import fast


def main(out: Path = Path(__file__).parent / "img" / "free_shapes.png") -> None:
    vs = (0.6, 0.7, 0.8, 0.9)
    fig, axes = plt.subplots(2, len(vs), figsize=(2.2 * len(vs), 4.6))
    for row, kind in enumerate(("prolate", "oblate")):
        for col, v in enumerate(vs):
            res = fast(Problem(mode="area_volume", v=v), spheroid(120, v, kind))
            g = res.geometry
            ax = axes[row, col]
            ax.plot(
                np.concatenate((g.rho, -g.rho[::-1])),
                np.concatenate((g.z, g.z[::-1])),
                "k-",
                lw=1.2,
                solid_joinstyle="round",
            )
            ax.set_aspect("equal")
            ax.set_xlim(-1.45, 1.45)
            ax.set_ylim(-2.45, 2.45)
            ax.set_title(f"{kind} v={v}\nE={res.energy:.4f}", fontsize=8)
            ax.axis("off")
    fig.suptitle("Free vesicles (N = 120, area 4π R0², E in 8πκ)", fontsize=9)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main()
