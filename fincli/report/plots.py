"""Matplotlib without a display, figures written atomically, and the pictures of a mesh."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import files
from .cases import ResultCase


def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt



def save(fig, path: Path) -> Path:
    """Write a figure under a temporary name (`files.atomic`) and close it."""
    plt = pyplot()
    try:
        with files.atomic(path) as tmp:
            fig.savefig(tmp, dpi=110)
    finally:
        plt.close(fig)
    return path



def fin_outline(ax, c: ResultCase, u=None, scale=0.0, color="k"):
    nodes = c.mesh["fin_nodes"] + (scale * u if u is not None else 0.0)
    tri = c.mesh["fin_elements"][:, :3]
    ax.triplot(nodes[:, 0], nodes[:, 1], tri, color=color, lw=0.2)



def figure_mesh(mesh, path: Path, title: str = "") -> Path:
    """The whole pool, and the root and the ply drops close up, with the ply regions shaded."""
    plt = pyplot()
    p, t, reg = mesh.points, mesh.triangles, mesh.region
    fin = p[np.unique(t[reg > 0])]
    x0, x1 = fin[:, 0].min(), fin[:, 0].max()
    y0, y1 = fin[:, 1].min(), fin[:, 1].max()
    fig = plt.figure(figsize=(11, 8), constrained_layout=True)
    gs = fig.add_gridspec(2, 2)
    views = [(fig.add_subplot(gs[0, :]), None),
             (fig.add_subplot(gs[1, 0]), (x0 - 0.01, x0 + 0.03, y0 - 0.01, y1 + 0.01)),
             (fig.add_subplot(gs[1, 1]), (x1 - 0.03, x1 + 0.01, y0 - 0.01, y1 + 0.01))]
    for ax, box in views:
        ax.tripcolor(p[:, 0], p[:, 1], t, facecolors=(reg > 0) * (1.0 + reg), cmap="Blues",
                     edgecolors="k", linewidth=0.1 if box is None else 0.3)
        if box:
            ax.set_xlim(box[0], box[1])
            ax.set_ylim(box[2], box[3])
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    views[1][0].set_title("root (clamped edge)", fontsize=9)
    views[2][0].set_title("free end of ply 1", fontsize=9)
    fig.suptitle(title)
    save(fig, path)
    return path



def figure_planform_mesh(mesh, path: Path, title: str = "") -> Path:
    """The plate's quadrilaterals on its planform, each laminate region shaded, the root edge
    (clamped) drawn heavy."""
    from matplotlib.collections import PolyCollection

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 8 * np.ptp(mesh.points[:, 1]) / max(np.ptp(mesh.points[:, 0]), 1e-9) + 1.0),
                           constrained_layout=True)
    polys = PolyCollection(mesh.points[mesh.quads], array=mesh.region.astype(float), cmap="Blues",
                           edgecolors="k", linewidths=0.3)
    polys.set_clim(-1, len(mesh.regions))
    ax.add_collection(polys)
    for a, b in mesh.edges["root"]:
        ax.plot(*mesh.points[[a, b]].T, "k", lw=2.5)
    ax.autoscale_view()
    ax.set_aspect("equal")
    ax.set_xlabel("x [m] (along the fin, root at x = 0)")
    ax.set_ylabel("z [m] (across)")
    labels = ", ".join(f"region {i}: plies {'-'.join(str(k + 1) for k in r)}" for i, r in enumerate(mesh.regions))
    ax.set_title(f"{title}\n{labels}", fontsize=9)
    save(fig, path)
    return path
