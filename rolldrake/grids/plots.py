"""map.png and sweep.png: cells of a grid of one to three parameters drawn
over the first two (a row of panels for the values of a third)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import to_rgba  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

MAX_PANELS = 6


def _panels(df, axes):
    """(label, sub-frame) per value of the third parameter (at most MAX_PANELS, evenly picked)."""
    if len(axes) < 3:
        return [("", df)]
    vals = np.unique(df[axes[2]].to_numpy())
    if len(vals) > MAX_PANELS:
        vals = vals[np.round(np.linspace(0, len(vals) - 1, MAX_PANELS)).astype(int)]
    return [(f"{axes[2]} = {v:g}", df[df[axes[2]] == v]) for v in vals]


def _grid_image(sub, axes, rgba_of):
    """An RGBA image over the first two parameters (one parameter: one row)."""
    xs = np.unique(sub[axes[0]].to_numpy())
    ys = np.unique(sub[axes[1]].to_numpy()) if len(axes) > 1 else np.array([0.0])
    img = np.ones((len(ys), len(xs), 4))
    ix = np.searchsorted(xs, sub[axes[0]].to_numpy())
    iy = np.searchsorted(ys, sub[axes[1]].to_numpy()) if len(axes) > 1 else np.zeros(len(sub), int)
    img[iy, ix] = rgba_of(sub)
    return xs, ys, img


def _extent(v):
    if len(v) == 1:
        return v[0] - 0.5, v[0] + 0.5
    d = (v[-1] - v[0]) / (len(v) - 1)
    return v[0] - d / 2, v[-1] + d / 2


def _draw(df, axes, path, title, rgba_of, legend, cmap, clabel, vmax=1.0):
    panels = _panels(df, axes)
    fig, axs = plt.subplots(
        1, len(panels), figsize=(4.2 * len(panels) + 1.6, 4.0 if len(axes) > 1 else 2.2), squeeze=False
    )
    for ax, (label, sub) in zip(axs[0], panels):
        xs, ys, img = _grid_image(sub, axes, rgba_of)
        ax.imshow(img, origin="lower", aspect="auto", interpolation="nearest", extent=(*_extent(xs), *_extent(ys)))
        ax.set_xlabel(axes[0])
        if len(axes) > 1:
            ax.set_ylabel(axes[1])
        else:
            ax.set_yticks([])
        ax.set_title(label, fontsize=9)
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0, vmax))
    fig.colorbar(sm, ax=axs[0].tolist(), label=clabel, fraction=0.04, pad=0.02)
    fig.legend(handles=legend, loc="lower center", ncol=min(len(legend), 3), fontsize=8, frameon=False)
    fig.suptitle(title, fontsize=10)
    fig.subplots_adjust(
        bottom=0.25 if len(axes) > 1 else 0.45, top=0.85 if len(axes) > 1 else 0.75, right=0.86, wspace=0.25
    )
    fig.savefig(path, dpi=110)
    plt.close(fig)


MAP_COLORS = {
    "invalid grasp": "#bdbdbd",
    "Condition 2 fails": "#6a3d9a",
    "Condition 1 fails": "#e31a1c",
    "Condition 3 fails": "#fdbf6f",
}


def plot_map(df, axes, path, name: str = "") -> None:
    """Regions: invalid, Condition 2, 1, 3 failing (first failing, in that
    order), and where all hold the margin as colour."""
    cmap = plt.get_cmap("viridis")

    def rgba(sub):
        out = np.zeros((len(sub), 4))
        err = (sub["error"] != "").to_numpy()
        c1 = sub["condition_1"].fillna(False).to_numpy(bool)
        c2 = sub["condition_2"].fillna(False).to_numpy(bool)
        c3 = sub["condition_3"].fillna(False).to_numpy(bool)
        out[:] = cmap(np.nan_to_num(sub["margin"].to_numpy(float)))
        out[~c3] = to_rgba(MAP_COLORS["Condition 3 fails"])
        out[~c1] = to_rgba(MAP_COLORS["Condition 1 fails"])
        out[~c2] = to_rgba(MAP_COLORS["Condition 2 fails"])
        out[err] = to_rgba(MAP_COLORS["invalid grasp"])
        return out

    legend = [Patch(color=c, label=k) for k, c in MAP_COLORS.items()] + [
        Patch(color=cmap(0.8), label="Conditions 1-3 hold (margin)")
    ]
    _draw(
        df,
        axes,
        path,
        f"Conditions 1-3 over {', '.join(axes)}" + (f" ({name})" if name else ""),
        rgba,
        legend,
        cmap,
        "margin",
    )


SWEEP_COLORS = {
    "contact lost": "#e31a1c",
    "left the pad": "#fb9a99",
    "slip": "#ff7f00",
    "unexpected contact": "#cab2d6",
    "diverged": "#6a3d9a",
    "timeout": "#b15928",
    "error": "#bdbdbd",
}


def plot_sweep(df, axes, path, error_columns, title: str, scale: float) -> None:
    """Failures by kind; runs that end well coloured by their largest final
    error (of the columns given, each divided by the component's scale)."""
    cmap = plt.get_cmap("Greens_r")

    def rgba(sub):
        err = np.max(np.abs(sub[error_columns].to_numpy(float)), axis=1) if error_columns else np.zeros(len(sub))
        out = cmap(np.clip(np.nan_to_num(err) / scale, 0, 1) * 0.8)
        kinds = sub["failure"].to_numpy()
        for k, c in SWEEP_COLORS.items():
            out[kinds == k] = to_rgba(c)
        return out

    present = set(df["failure"])
    legend = [Patch(color=cmap(0.1), label="none (final error)")] + [
        Patch(color=c, label=k) for k, c in SWEEP_COLORS.items() if k in present
    ]
    _draw(df, axes, path, title, rgba, legend, cmap, f"final |error| [m, rad], max {scale:.1e}", vmax=scale)
