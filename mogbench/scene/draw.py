"""Top-down drawings of scenes and plans (matplotlib, headless)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mogbench.scene.format import ROBOT_BASE_XY, Scene
from mogbench.grasp import Grasp
from mogbench.gripper import ROBOTIQ_2F85
from mogbench.state import State


def draw_scene(
    scene: Scene, path: str | Path, state: State | None = None, title: str | None = None, grasp: Grasp | None = None
) -> None:
    """Draw objects (coloured by cluster, labelled with cluster ids), the
    workspace outline and the robot base. ``state`` overrides the polygons."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon as MplPolygon

    from mogbench.io import write_bytes_atomic

    fig, ax = plt.subplots(figsize=(8, 6.5), dpi=120)
    cmap = plt.get_cmap("tab20")
    polys = {o.id: o.vertices for o in scene.objects}
    if state is not None:
        polys = {o.id: o.vertices for o in state.objects}
    cluster_of = {o.id: o.cluster for o in scene.objects}
    for oid, v in polys.items():
        c = cluster_of.get(oid)
        colour = cmap((c or 0) % 20) if c is not None else (0.6, 0.6, 0.6, 1)
        ax.add_patch(MplPolygon(v, closed=True, facecolor=colour, edgecolor="k", linewidth=0.6, alpha=0.9))
        ax.text(*v.mean(axis=0), str(oid), ha="center", va="center", fontsize=5)
    for cl in scene.clusters:
        ax.annotate(
            f"C{cl['id']}", cl["centre"], fontsize=8, color="navy", weight="bold", ha="center",
            xytext=(0, 14), textcoords="offset points",
        )
    if grasp is not None:
        g = ROBOTIQ_2F85
        a, b = grasp.closing_axis, grasp.jaw_axis
        c = np.array([grasp.x, grasp.y])
        for sign in (1, -1):
            inner = c + sign * a * g.max_opening / 2
            outer = inner + sign * a * g.finger_thickness
            jaw = np.array([inner - b * g.pad_width / 2, outer - b * g.pad_width / 2,
                            outer + b * g.pad_width / 2, inner + b * g.pad_width / 2])
            ax.add_patch(MplPolygon(jaw, closed=True, facecolor="none", edgecolor="red", linewidth=1.5))
        ax.plot(*np.stack([c - a * g.max_opening / 2, c + a * g.max_opening / 2]).T, "r-", linewidth=0.8)
    ws = scene.workspace.outline()
    ax.plot(*np.vstack([ws, ws[:1]]).T, "k--", linewidth=1, label="workspace")
    ax.plot(*ROBOT_BASE_XY, "ks", markersize=10, label="UR5 base")
    ax.set_aspect("equal")
    ax.set_xlim(ws[:, 0].min() - 0.05, ws[:, 0].max() + 0.05)
    ax.set_ylim(min(ROBOT_BASE_XY[1], ws[:, 1].min()) - 0.05, ws[:, 1].max() + 0.05)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="lower right", fontsize=7)
    ax.set_title(title or f"scene seed {scene.seed}: {len(polys)} objects, {len(scene.clusters)} clusters")
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", bbox_inches="tight")
    plt.close(fig)
    write_bytes_atomic(Path(path), buf.getvalue())
