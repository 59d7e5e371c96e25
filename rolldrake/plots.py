"""Fig. 6 panels: (a) motion of the objects, (b)-(e) zeta desired and actual."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

LABELS = {"x": "x_{B%d}", "y": "y_{B%d}", "phi": r"\phi_{B%d}"}


def _label(name: str, order: list[str]) -> str:
    obj, coord = name.rsplit(".", 1)
    k = order.index(obj) + 1
    unit = "rad" if coord == "phi" else "m"
    return f"${LABELS.get(coord, coord + '_{B%d}') % k}$ [{unit}]"


def plot_tracking(log: dict, zeta: tuple[str, ...], path, title: str = "") -> None:
    t, z, zd, p_B = log["t"], log["zeta"], log["zeta_d"], log["p_B"]
    order = list(dict.fromkeys(n.rsplit(".", 1)[0] for n in zeta))
    fig = plt.figure(figsize=(13, 7), constrained_layout=True)
    grid = fig.add_gridspec(2, 4)
    colors = ["tab:blue", "tab:orange", "tab:green", "tab:red"]
    ax = fig.add_subplot(grid[0, :2])
    for i in range(p_B.shape[1]):
        c = colors[i % len(colors)]
        for k, ls in ((0, ":"), (-1, "-")):
            x, y, phi = p_B[k, i]
            ax.add_patch(plt.Circle((x, y), 0.1, fill=False, color=c, ls=ls, lw=1))
            ax.plot([x, x + 0.1 * np.cos(phi)], [y, y + 0.1 * np.sin(phi)], color=c, ls=ls, lw=1)
        ax.plot(p_B[:, i, 0], p_B[:, i, 1], color=c, lw=2, label=f"object {i + 1}")
    ax.set_aspect("equal")
    ax.set_xlim(-0.25, 0.25)
    ax.set_ylim(-0.12, 0.12)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("(a) motion of the objects (dotted: start, solid: end)")
    ax.legend(loc="upper center", fontsize=8, ncol=2)
    # the centres move by millimetres: their paths magnified, relative to the start
    for i in range(min(2, p_B.shape[1])):
        a = fig.add_subplot(grid[1, i])
        d = (p_B[:, i, :2] - p_B[0, i, :2]) * 1e3
        a.plot(d[:, 0], d[:, 1], color=colors[i], lw=1.4)
        a.plot(0, 0, "k.", ms=6)
        a.plot(d[-1, 0], d[-1, 1], "o", color=colors[i], ms=4)
        a.set_aspect("equal", adjustable="datalim")
        a.set_xlabel("x - x(0) [mm]")
        a.set_ylabel("y - y(0) [mm]")
        a.set_title(f"(a) centre of object {i + 1}, magnified (black: start)", fontsize=9)
        a.grid(alpha=0.3)
    for k, name in enumerate(zeta):
        a = fig.add_subplot(grid[k // 2, 2 + k % 2])
        a.plot(t, zd[:, k], "k--", lw=1.2, label="desired")
        a.plot(t, z[:, k], color=colors[k], lw=1.6, label="actual")
        a.set_xlabel("t [s]")
        a.set_ylabel(_label(name, order))
        a.set_title(f"({'bcde'[k]}) {_label(name, order).split(' [')[0]}")
        a.grid(alpha=0.3)
        err = z[-1, k] - zd[-1, k]
        a.text(0.98, 0.04, f"error at {t[-1]:.2f} s: {err:+.2e}", transform=a.transAxes, ha="right", fontsize=8)
        if k == 0:
            a.legend(fontsize=8)
    if title:
        fig.suptitle(f"Trajectory tracking of two rolling objects (Fig. 6), {title}")
    fig.savefig(path, dpi=110)
    plt.close(fig)
