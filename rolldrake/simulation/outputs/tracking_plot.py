"""tracking.png for any grasp, in the layout of Fig. 6: (a) the motion of the
objects (start dotted, end solid; radii from the grasp) and their centre
paths magnified, then one panel per zeta component, desired and actual (and
the controller's estimate when it did not read the true state)."""

from __future__ import annotations

import math
import string

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

LABELS = {"x": "x_{B%d}", "y": "y_{B%d}", "phi": r"\phi_{B%d}"}
COLORS = plt.rcParams["axes.prop_cycle"].by_key()["color"]


def zeta_label(name: str, order: list[str]) -> str:
    """'right.y' -> '$y_{B2}$ [m]' (objects numbered in grasp order)."""
    obj, coord = name.rsplit(".", 1)
    k = order.index(obj) + 1
    unit = "rad" if coord == "phi" else "m"
    return f"${LABELS.get(coord, coord + '_{B%d}') % k}$ [{unit}]"


def plot_tracking(
    log: dict,
    zeta,
    radii,
    path,
    title: str = "",
    failure: str | None = None,
    objects: list[str] | None = None,
    suptitle: str | None = None,
) -> None:
    t, z, zd, p_B = log["t"], log["zeta"], log["zeta_d"], log["p_B"]
    # what the controller read, when it was not the truth (sensing: joints, camera)
    sensed = log.get("zeta_est")
    sensed = sensed if sensed is not None and not np.array_equal(sensed, z) else None
    zeta = list(zeta)
    order = objects or list(dict.fromkeys(n.rsplit(".", 1)[0] for n in zeta))
    m, I_M = p_B.shape[1], len(zeta)
    cols = 2 if I_M <= 4 else 3
    rows = max(2, math.ceil(I_M / cols))
    fig = plt.figure(figsize=(6.5 + 3.2 * cols, 3.4 * rows), constrained_layout=True)
    grid = fig.add_gridspec(rows, 2 + cols)
    ax = fig.add_subplot(grid[: rows - 1, :2])
    if len(t):
        for i in range(m):
            c = COLORS[i % len(COLORS)]
            R = radii[i]
            for k, ls in ((0, ":"), (-1, "-")):
                x, y, phi = p_B[k, i]
                ax.add_patch(plt.Circle((x, y), R, fill=False, color=c, ls=ls, lw=1))
                ax.plot([x, x + R * np.cos(phi)], [y, y + R * np.sin(phi)], color=c, ls=ls, lw=1)
            ax.plot(p_B[:, i, 0], p_B[:, i, 1], color=c, lw=2, label=f"object {i + 1}")
        ends = p_B[[0, -1], :, :2].reshape(-1, 2)  # start and end poses
        r2 = np.tile(np.array(radii), 2)[:, None]
        lo, hi = (ends - r2).min(axis=0), (ends + r2).max(axis=0)
        pad = 0.1 * (hi - lo).max()
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("(a) motion of the objects (dotted: start, solid: end)")
    ax.legend(loc="upper center", fontsize=8, ncol=min(m, 4))
    # the centres move by millimetres: their paths magnified, relative to the start
    a = fig.add_subplot(grid[rows - 1, :2])
    for i in range(m):
        if len(t):
            d = (p_B[:, i, :2] - p_B[0, i, :2]) * 1e3
            a.plot(d[:, 0], d[:, 1], color=COLORS[i % len(COLORS)], lw=1.4, label=f"object {i + 1}")
            a.plot(d[-1, 0], d[-1, 1], "o", color=COLORS[i % len(COLORS)], ms=4)
    a.plot(0, 0, "k.", ms=6)
    a.set_aspect("equal", adjustable="datalim")
    a.set_xlabel("x - x(0) [mm]")
    a.set_ylabel("y - y(0) [mm]")
    a.set_title("(a, magnified) centre paths from the start (black)", fontsize=9)
    a.grid(alpha=0.3)
    for k, name in enumerate(zeta):
        a = fig.add_subplot(grid[k // cols, 2 + k % cols])
        a.plot(t, zd[:, k], "k--", lw=1.2, label="desired")
        obj = order.index(name.rsplit(".", 1)[0]) if name.rsplit(".", 1)[0] in order else k
        a.plot(t, z[:, k], color=COLORS[obj % len(COLORS)], lw=1.6, label="actual")
        if sensed is not None:
            a.plot(t, sensed[:, k], color="0.45", ls=":", lw=1.4, label="sensed (estimate)")
        a.set_xlabel("t [s]")
        a.set_ylabel(zeta_label(name, order))
        head = f"({string.ascii_lowercase[1 + k]}) {zeta_label(name, order).split(' [')[0]}"
        if len(t):
            head += f", error at {t[-1]:.2f} s: {z[-1, k] - zd[-1, k]:+.1e}"
        a.set_title(head, fontsize=10)
        a.ticklabel_format(axis="y", useOffset=False)
        a.grid(alpha=0.3)
        if k == 0:
            a.legend(fontsize=8)
    head = suptitle or f"Trajectory tracking of {m} rolling object{'s' if m > 1 else ''}"
    fig.suptitle(f"{head}, {title}" if title else head)
    if failure:
        fig.supxlabel(f"FAILED: {failure}", color="tab:red", fontsize=10)  # its own row: clear of the axes' labels
    fig.savefig(path, dpi=110)
    plt.close(fig)
