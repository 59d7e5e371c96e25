"""hand.png: a generated hand at its nominal posture with its grasp: the
discs, each finger's links and pad, the joints, and the contact points."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Circle, Polygon  # noqa: E402

from rolldrake.simulation.plant.hand_design import LINK_COLOR, PAD_COLOR  # noqa: E402

DISC_COLOR = "#9ecae1"


def _rect(a, b, w, side=0.0) -> np.ndarray:
    """Corners of the strip from a to b of width w, centred on the segment
    (side 0) or lying on its -normal side (side -1)."""
    e = (b - a) / np.linalg.norm(b - a)
    nrm = np.array([-e[1], e[0]])
    lo, hi = (-w / 2, w / 2) if side == 0 else (-w, 0.0)
    return np.array([a + lo * nrm, b + lo * nrm, b + hi * nrm, a + hi * nrm])


def draw_hand(grasp, designs, title: str = ""):
    """The figure (matplotlib) of `designs` (hand_design.design_hand) holding `grasp`."""
    fig, ax = plt.subplots(figsize=(7, 6))
    for o in grasp.objects:
        ax.add_patch(Circle(o.position, o.radius, facecolor=DISC_COLOR, edgecolor="k", lw=1, zorder=1))
        ax.text(*o.position, o.name, ha="center", va="center", fontsize=9, zorder=5)
    for d, fc in zip(designs, grasp.finger_contacts):
        pts = list(d.o)
        for k in range(len(d.o) - 1):  # proximal links, joint to joint
            ax.add_patch(Polygon(_rect(d.o[k], d.o[k + 1], d.link_width), facecolor=LINK_COLOR, edgecolor="k", lw=0.6))
        e = np.array([np.cos(d.pad_angle), np.sin(d.pad_angle)])
        n = np.array([-e[1], e[0]])  # the pad's normal, into the object
        foot = d.o[-1] + max(d.stem - d.pad_depth, 1e-9) * n  # the stem: distal joint to the back of the pad
        ax.add_patch(Polygon(_rect(d.o[-1], foot, d.link_width), facecolor=LINK_COLOR, edgecolor="k", lw=0.6))
        a, b = d.pad_origin, d.pad_origin + d.pad_length * e
        ax.add_patch(Polygon(_rect(a, b, d.pad_depth, -1), facecolor="none", edgecolor=PAD_COLOR, lw=0.6, ls=":"))
        ax.add_patch(Polygon(_rect(a, b, d.pad_width, -1), facecolor=PAD_COLOR, edgecolor="k", lw=0.6, zorder=2))
        ax.plot(*np.array(pts).T, "o", ms=3, mfc="w", mec="k", zorder=4)
        ax.plot(*d.o[0], "s", ms=7, color="0.3", zorder=4)
        ob = grasp.objects[fc.object]
        P = ob.position + ob.radius * fc.direction
        ax.plot(*P, "x", color="tab:red", ms=8, mew=2, zorder=6)
        ax.annotate(d.name, d.o[0], textcoords="offset points", xytext=(6, 6), fontsize=9)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.margins(0.08)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m] (gravity -y)")
    ax.set_title(title or "generated hand at its nominal posture (x: finger contacts)", fontsize=10)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def save_hand_png(path, grasp, designs, title: str = "") -> None:
    fig = draw_hand(grasp, designs, title)
    try:
        fig.savefig(path, dpi=110)
    finally:
        plt.close(fig)
