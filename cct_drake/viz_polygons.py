"""The polygon parts of a problem's picture: polygon obstacles, a workspace outline, a goal
polygon, and their tightened sets (drawn by :func:`cct_drake.viz.plot_problem`).

The tightened sets are drawn with shapely's buffer (inflated obstacles, eroded workspace and
goal), for the picture only: what is free is decided by the clearance function of
:mod:`cct_drake.geometry`, exactly.
"""

from __future__ import annotations

import numpy as np
from matplotlib.patches import Polygon as PolygonPatch

from cct_drake.problems import PlanningProblem, Polygon

TIGHT_STYLE = {"fill": False, "linestyle": "--", "linewidth": 1.0}


def _rings(shape) -> list[np.ndarray]:
    """The exterior rings of a shapely (multi)polygon, empty parts dropped."""
    parts = getattr(shape, "geoms", [shape])
    return [np.asarray(p.exterior.coords) for p in parts if not p.is_empty]


def plot_polygons(problem: PlanningProblem, ax, margin: float = 0.0,
                  label: str | None = None) -> None:
    """Draw the problem's polygons on ``ax``; with ``margin > 0`` their tightened sets too.

    Polygon obstacles are filled grey (dashed red when inflated by ``margin``), a workspace
    outline is a black line (eroded: dashed red), a goal polygon is filled green (eroded:
    dashed green). Circles, the box and a goal disc are :func:`cct_drake.viz.plot_problem`'s.
    """
    import shapely

    polygons = [o for o in problem.obstacles if isinstance(o, Polygon)]
    for i, obs in enumerate(polygons):
        ax.add_patch(PolygonPatch(obs.as_array(), closed=True, color="0.35", zorder=2,
                                  label="polygon obstacle" if i == 0 else None))
        if margin > 0:
            for ring in _rings(shapely.Polygon(obs.vertices).buffer(margin, quad_segs=16)):
                ax.add_patch(PolygonPatch(ring, closed=True, color="tab:red", **TIGHT_STYLE,
                                          label=label if i == 0 else None))
    outline = problem.workspace.outline
    if outline is not None:
        for patch in ax.patches:  # the bounding box stays only as the clip of the goal disc
            if patch.get_gid() == "workspace":
                patch.set_visible(False)
        ax.add_patch(PolygonPatch(outline.as_array(), closed=True, fill=False, color="k",
                                  label="workspace"))
        if margin > 0:
            for ring in _rings(shapely.Polygon(outline.vertices).buffer(-margin)):
                ax.add_patch(PolygonPatch(ring, closed=True, color="tab:red", **TIGHT_STYLE))
    goal = problem.goal
    if isinstance(goal, Polygon):
        ax.add_patch(PolygonPatch(goal.as_array(), closed=True, color="tab:green", alpha=0.25,
                                  label="goal"))
        if margin > 0:
            for k, ring in enumerate(_rings(shapely.Polygon(goal.vertices).buffer(-margin))):
                ax.add_patch(PolygonPatch(ring, closed=True, color="tab:green", **TIGHT_STYLE,
                                          label="tightened goal" if k == 0 else None))
