"""lift.png: snapshots of the lift (start, lift-off, half the rise, end) and
the discs' heights, rotations and contact forces against time."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

COLORS = ["tab:blue", "tab:red"]


def snapshot_indices(log: dict, summary: dict) -> list[tuple[str, int]]:
    t, p = log["t"], log["p_B"]
    out = [("start", 0)]
    if summary.get("lift_off_time") is not None:
        out.append(
            (f"lift-off, t = {summary['lift_off_time']:.3f} s", int(np.searchsorted(t, summary["lift_off_time"])))
        )
    rise = p[:, :, 1].mean(axis=1) - p[0, :, 1].mean()
    if len(t) > 2 and rise[-1] > 0:
        k = int(np.argmax(rise >= 0.5 * rise[-1]))
        out.append((f"half the rise, t = {t[k]:.3f} s", k))
    out.append((f"end, t = {t[-1]:.2f} s", len(t) - 1))
    return out


def draw_scene(ax, ls, log: dict, k: int, title: str) -> None:
    R = [o.radius for o in ls.grasp.objects]
    ax.axhspan(ls.table_top - 0.3 * R[0], ls.table_top, color="#c8a97e")
    for i, (x, y, phi) in enumerate(log["p_B"][k]):
        ax.add_patch(plt.Circle((x, y), R[i], fill=True, fc=COLORS[i], alpha=0.25, ec=COLORS[i], lw=1.5))
        ax.plot([x, x + R[i] * np.cos(phi)], [y, y + R[i] * np.sin(phi)], color=COLORS[i], lw=1.5)
        ax.plot(*log["p_B"][0, i, :2], "+", color=COLORS[i], ms=6)
    for seg in link_segments(ls, log, k):
        ax.plot(seg[:-1, 0], seg[:-1, 1], "o", color="0.3", ms=3)
        ax.plot(seg[:-1, 0], seg[:-1, 1], "-", color="0.45", lw=3, solid_capstyle="butt")
        ax.plot(seg[-2:, 0], seg[-2:, 1], "-", color="tab:orange", lw=3, solid_capstyle="butt")
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=9)
    ax.tick_params(labelsize=7)


def plot_lift(ls, log: dict, summary: dict, path) -> None:
    t = log["t"]
    snaps = snapshot_indices(log, summary)
    fig = plt.figure(figsize=(4 * len(snaps), 7.5), constrained_layout=True)
    grid = fig.add_gridspec(2, 3 * len(snaps))
    pts = np.vstack([np.vstack(s) for s in (ls.poses[0].o, ls.poses[1].o)] + [log["p_B"][:, :, :2].reshape(-1, 2)])
    R = ls.grasp.objects[0].radius
    lo, hi = pts.min(axis=0) - 1.2 * R, pts.max(axis=0) + 0.5 * R
    lo[1] = ls.table_top - 0.3 * R
    for c, (title, k) in enumerate(snaps):
        ax = fig.add_subplot(grid[0, 3 * c : 3 * c + 3])
        draw_scene(ax, ls, log, k, title)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
    w = 3 * len(snaps) // 3
    names = [o.name for o in ls.grasp.objects]
    a = fig.add_subplot(grid[1, :w])
    for i, nm in enumerate(names):
        a.plot(
            t,
            (log["p_B"][:, i, 1] - log["p_B"][0, i, 1]) / ls.grasp.objects[i].radius,
            color=COLORS[i],
            lw=1.6,
            ls="-" if i == 0 else "--",
            label=nm,
        )
    a.axhline(summary.get("lift_threshold", 1.0), color="k", lw=0.8, ls=":", label="lifted threshold")
    a.set_xlabel("t [s]")
    a.set_ylabel("rise y - y(0) [radii]")
    a.set_title("heights of the discs")
    a.legend(fontsize=8)
    a.grid(alpha=0.3)
    a = fig.add_subplot(grid[1, w : 2 * w])
    for i, nm in enumerate(names):
        a.plot(t, log["p_B"][:, i, 2], color=COLORS[i], lw=1.6, label=f"$\\phi$ {nm}")
    a.set_xlabel("t [s]")
    a.set_ylabel("rotation $\\phi_{Bi}$ [rad]")
    a.set_title("rotations (opposite, like gears)")
    a.legend(fontsize=8)
    a.grid(alpha=0.3)
    a = fig.add_subplot(grid[1, 2 * w :])
    cn = list(log["contact_names"])
    fn = log["f_normal"]
    for i, nm in enumerate(names):
        a.plot(t, log["table_force"][:, i], color=COLORS[i], lw=1.2, ls=":", label=f"table on {nm}")
    for k, nm in enumerate(cn):
        if nm.startswith("f1.") and fn[:, k].max() > 1e-3:
            a.plot(t, fn[:, k], lw=1.2, label=nm)
    k = next(k for k, nm in enumerate(cn) if "-" in nm and not nm.startswith(("f", "table")))
    a.plot(t, fn[:, k], "k", lw=1.2, label=cn[k])
    a.set_yscale("symlog", linthresh=1.0)
    a.set_xlabel("t [s]")
    a.set_ylabel("normal force [N]")
    a.set_title("contact forces (left finger, table, between discs)")
    a.legend(fontsize=7, ncol=2)
    a.grid(alpha=0.3)
    tau = ", ".join(f"{x:+.2f}" for x in summary.get("torques", []))
    verdict = "equilibrium grasp reached" if summary.get("equilibrium") else "NOT an equilibrium lift"
    fig.suptitle(
        f"Section X lift, {summary.get('contact_model')} contact, alpha = {summary.get('alpha_deg'):.0f} deg, mu = "
        f"{summary.get('friction')}, "
        f"constant torques [{tau}] N m: {verdict}"
    )
    fig.savefig(path, dpi=100)
    plt.close(fig)


def link_segments(ls, log: dict, k: int) -> list[np.ndarray]:
    """Per finger, the (s + 1) x 2 polyline of its links' inner surfaces at log sample k."""
    out = []
    for j, f in enumerate(ls.fingers):
        o, T = f.chain(log["q"][k, j * f.s : (j + 1) * f.s])
        out.append(np.vstack([o, T[:2] + ls.link_lengths[-1] * np.array([np.cos(T[2]), np.sin(T[2])])]))
    return out
