"""Pictures of problems, tubes, certificates and experiment summaries (matplotlib).

Every function draws on a given axes (or makes a figure) and returns the figure; nothing is
shown or saved here, so the CLI, notebooks and tests decide what to do with it. Every picture
carries a legend naming what it draws, so that it reads without the code.
"""

from __future__ import annotations

import textwrap

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Circle as CirclePatch
from matplotlib.patches import Polygon, Rectangle

from cct_drake.problems import PlanningProblem
from cct_drake.problems import Polygon as ProblemPolygon
from cct_drake.stats import FEW_PLANS
from cct_drake.tube import Tube
from cct_drake.viz_compare import plot_comparison
from cct_drake.viz_polygons import plot_polygons
from cct_drake.viz_rates import column, differs, rate_points, sideways

__all__ = ["animate_execution", "certificate_verdict", "plot_comparison", "plot_problem",
           "plot_solve", "plot_summary", "plot_summary_column", "plot_tube", "tube_outline"]

TIGHT_STYLE = {"fill": False, "linestyle": "--", "linewidth": 1.0}
TUBE_STYLE = {"color": "tab:blue", "alpha": 0.08, "lw": 0}
WORKSPACE_GID = "workspace"


def _axes(ax):
    if ax is None:
        fig, ax = plt.subplots(figsize=(5.5, 5.5))
        return fig, ax
    return ax.figure, ax


def plot_problem(problem: PlanningProblem, ax=None, margin: float | None = None):
    """Workspace, obstacles, start and goal; with ``margin``, the tightened sets over them.

    ``margin`` defaults to the problem's largest margin (none for an original problem). The
    goal is drawn clipped to the workspace, as only that part of it can be reached.
    """
    fig, ax = _axes(ax)
    ws = problem.workspace
    margin = float(problem.tube.offsets.max()) if margin is None else margin
    ax.add_patch(Rectangle((ws.xmin, ws.ymin), ws.width, ws.height, fill=False, color="k",
                           gid=WORKSPACE_GID))
    for i, obs in enumerate(_circles(problem)):
        ax.add_patch(CirclePatch(obs.center, obs.radius, color="0.35", zorder=2,
                                 label="obstacle" if i == 0 else None))
    goal = problem.goal
    if not isinstance(goal, ProblemPolygon):
        _clip_to_workspace(ax, CirclePatch(goal.center, goal.radius, color="tab:green",
                                           alpha=0.25, label="goal"))
    plot_polygons(problem, ax, margin, f"tightened by {margin:.3g}")
    if margin > 0:
        _plot_tightened(problem, ax, margin, f"tightened by {margin:.3g}")
    start = problem.positions(problem.x_init)
    ax.plot(*start, marker="o", color="tab:blue", zorder=5, ls="none", label="start")
    pad = 0.05 * max(ws.width, ws.height)
    ax.set_xlim(ws.xmin - pad, ws.xmax + pad)
    ax.set_ylim(ws.ymin - pad, ws.ymax + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    return fig


def _circles(problem: PlanningProblem) -> list:
    """The circular obstacles (the polygons are :func:`plot_polygons`')."""
    return [o for o in problem.obstacles if not isinstance(o, ProblemPolygon)]


def _clip_to_workspace(ax, patch) -> None:
    """Add ``patch`` drawn only inside the workspace (the rectangle :func:`plot_problem`
    drew)."""
    box = next(p for p in ax.patches if p.get_gid() == WORKSPACE_GID)
    ax.add_patch(patch).set_clip_path(box.get_path(), box.get_transform())


def _plot_tightened(problem: PlanningProblem, ax, margin: float, label: str) -> None:
    """The free and goal sets shrunk by ``margin``: dashed red walls and obstacles, a dashed
    green goal."""
    ws, goal = problem.workspace, problem.goal
    if ws.outline is None and ws.width > 2 * margin and ws.height > 2 * margin:
        ax.add_patch(Rectangle((ws.xmin + margin, ws.ymin + margin), ws.width - 2 * margin,
                               ws.height - 2 * margin, color="tab:red", **TIGHT_STYLE))
    for i, obs in enumerate(_circles(problem)):
        ax.add_patch(CirclePatch(obs.center, obs.radius + margin, color="tab:red",
                                 label=label if i == 0 else None, **TIGHT_STYLE))
    if goal.radius > margin and not isinstance(goal, ProblemPolygon):
        _clip_to_workspace(ax, CirclePatch(goal.center, goal.radius - margin, color="tab:green",
                                           label="tightened goal", **TIGHT_STYLE))


def _capsule(a, b, radius: float, n: int = 16) -> Polygon:
    """The capsule of the segment ``a``–``b`` (positions, (2,)) and ``radius``: a polygon."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    heading = np.arctan2(*(b - a)[::-1]) if np.any(b != a) else 0.0
    half = np.linspace(-np.pi / 2, np.pi / 2, n)
    ends = [b + radius * np.column_stack([np.cos(heading + half), np.sin(heading + half)]),
            a + radius * np.column_stack([np.cos(heading + np.pi + half),
                                          np.sin(heading + np.pi + half)])]
    return Polygon(np.vstack(ends), closed=True, **TUBE_STYLE)


def tube_outline(problem: PlanningProblem, positions, tube=None
                 ) -> tuple[np.ndarray, np.ndarray]:
    """The balls' radii and the segments of a tube along positions, as :func:`plot_tube`
    draws them.

    Parameters
    ----------
    problem : PlanningProblem
        Its start anchors the tube's displacements; its horizon the per-step arrays.
    positions : numpy.ndarray, shape (T + 1, 2)
        Consecutive positions from step 0.
    tube : Tube, float or array_like of shape (H + 1,), optional
        The tube (:mod:`cct_drake.tube`: per-step, sloped or capsule); by default the
        problem's own.

    Returns
    -------
    radii : numpy.ndarray, shape (T + 1,)
    segments : numpy.ndarray, shape (T + 1, 2, 2)
        The two ends of each step's segment (both the position for a ball).
    """
    tube = problem.tube if tube is None else Tube.of(tube).per_step(problem.horizon)
    steps = np.minimum(np.arange(len(positions)), problem.horizon)
    radii = np.broadcast_to(tube.radii(positions, problem.start, steps), (len(positions),))
    return radii, np.stack(tube.ends(positions, problem.start, steps), axis=1)


def plot_tube(problem: PlanningProblem, nominal_states, radii=None, ax=None, every: int = 5,
              true_states=None, segments=None):
    """A nominal trajectory with its tube (every ``every``-th step) and true executions.

    ``radii`` is one radius per step (``(T + 1,)`` or a scalar, a certificate's ``radii``),
    with ``segments`` (``(T + 1, 2, 2)``, a certificate's ``segments``) for a capsule tube:
    each step's capsule (its segment widened by the step's radius) and the segment inside it.
    A :class:`~cct_drake.tube.Tube` or None (the problem's own tube) is drawn through
    :func:`tube_outline` instead, per-step, sloped and capsule tubes alike.
    """
    fig, ax = _axes(ax)
    pos = problem.positions(np.asarray(nominal_states))
    if radii is None or isinstance(radii, Tube):
        radii, segments = tube_outline(problem, pos, radii)
    radii = np.broadcast_to(np.asarray(radii, dtype=float), (len(pos),))
    ends = pos[:, None, :] if segments is None else np.asarray(segments, dtype=float)
    label = f"tube (every {every} steps)"
    for t in [*list(range(0, len(pos), every)), len(pos) - 1]:
        capsule = bool(np.ptp(ends[t], axis=0).any())
        if np.isfinite(radii[t]) and radii[t] > 0:
            patch = (_capsule(ends[t][0], ends[t][-1], radii[t]) if capsule
                     else CirclePatch(ends[t][0], radii[t], **TUBE_STYLE))
            patch.set_label(label)
            label = None
            ax.add_patch(patch)
        if capsule:
            ax.plot(ends[t][:, 0], ends[t][:, 1], color="tab:blue", lw=0.6, alpha=0.35)
    ax.plot(pos[:, 0], pos[:, 1], color="tab:blue", lw=1.5, label="nominal")
    if true_states is not None:
        runs = np.asarray(true_states)
        runs = runs[None] if runs.ndim == 2 else runs
        for i, run in enumerate(runs):
            p = problem.positions(run)
            ax.plot(p[:, 0], p[:, 1], color="tab:orange", lw=1.0, alpha=0.8,
                    label="true" if i == 0 else None)
    return fig


def certificate_verdict(certificate) -> str:
    """A certificate in words, for a title: ``certified`` or ``NOT certified: <reason>``."""
    return "certified" if certificate.certified else f"NOT certified: {certificate.reason}"


def plot_solve(report, ax=None, index: int | None = None, caption: str | None = None):
    """The picture of one ``cct-drake solve`` run: problem, tightening, tube and verdict.

    The tightened sets are drawn at the tube's radius when it has one radius for every step
    (the paper's scores); a per-step tube (a profile or a capsule) gets its obstacles
    tightened by its largest radius, dashed. ``index`` is the test problem's number and
    ``caption`` the calibration's score, method and size
    (:func:`~cct_drake.workflows.captions.calibration_caption`), for the title.
    """
    fig, ax = _axes(ax)
    q = report.q if np.isfinite(report.q) else 0.0
    ev = report.evaluation
    radii = None if ev is None else ev.certificate.radii
    constant = radii is None or np.ptp(radii) == 0
    margin = (q if radii is None else float(radii[0])) if constant else 0.0
    plot_problem(report.problem, ax, margin=margin)
    if not constant:
        _plot_tightened(report.problem, ax, float(np.max(radii)),
                        f"tightened by the largest radius {np.max(radii):.3g}")
    if ev is not None:
        cert = ev.certificate
        plot_tube(report.problem, cert.nominal_states, cert.radii, ax, true_states=ev.true_states,
                  segments=cert.segments)
        if not cert.certified and cert.failed_step is not None:
            p = report.problem.positions(cert.nominal_states[cert.failed_step])
            ax.plot(*p, marker="x", color="red", ms=10, mew=2, ls="none",
                    label="certificate fails")
        outcome = "task completed" if ev.task_completed else "task failed"
        title = f"{certificate_verdict(cert)}; {outcome}"
    else:
        title = f"no plan ({report.plan.status.value})"
    beta = report.system.beta
    head = ", ".join(part for part in (
        report.plan.planner, None if index is None else f"problem {index}",
        None if beta is None else f"β={beta:g}",
        f"1-α={1 - report.alpha:.2g}", f"q={report.q:.3g}") if part)
    ax.set_title("\n".join(line for line in (head, caption, title) if line), fontsize=9)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)
    return fig


METRICS = [
    ("coverage", "empirical coverage", "n_found"),
    ("planner_success_rate", "planner success rate", "n_problems"),
    ("task_completion_rate", "task-completion rate", "n_found"),
]
"""(summary column, axis label, the column of its denominator n)."""


def _plot_group(g, axes, colour, label, shift: float, certified: bool) -> bool:
    """One true system's points on the summary panels; whether a level had an infinite q."""
    infinite = np.isinf(column(g, "q"))
    for ax, (col, _, n_col) in zip(axes[:3], METRICS, strict=True):
        rate = g[col].to_numpy(dtype=float).copy()
        if col == "planner_success_rate":
            rate[infinite] = np.nan
        rate_points(ax, g.level, rate, column(g, n_col), colour, label=label)
    if certified:
        rate = column(g, "certified_success_rate")
        rate[infinite] = np.nan
        rate_points(axes[1], g.level, rate, column(g, "n_problems"), colour, ls="-.",
                     lw=0.9, marker="D")
    if infinite.any():  # side by side: the crosses of several systems do not hide each other
        axes[1].plot(g.level[infinite] + shift, np.zeros(infinite.sum()), "x", color=colour,
                     ms=7, mew=1.5, ls="none")
    rate_points(axes[2], g.level, g.baseline_task_completion_rate,
                 column(g, "n_baseline"), colour, ls="--", lw=0.9, alpha=0.6)
    if len(axes) > 3:
        axes[3].plot(g.level, np.where(infinite, np.nan, column(g, "q")), "-o", ms=3,
                     color=colour)
        axes[3].plot(g.level, column(g, "q_tightened"), "--", color=colour, lw=0.9)
    return bool(infinite.any())


def plot_summary_column(summary, axes, title: str | None = None):
    """The paper's figure column for one system: coverage, success and task completion.

    One colour per true system (beta), each point with its 95 % Wilson interval from its n
    (hollow when n < 10: too few plans to read much into); the ``1 - α`` diagonal in grey;
    the nominal baseline's task completion dashed in the same colour. A level whose
    radius q is infinite (too few calibration problems for it) is marked with a cross on
    the success panel instead of a success of 0, each system's crosses shifted a little
    sideways. Where the certificate rejected returned plans (``certified_success_rate``
    below ``planner_success_rate``: a deployment-matched radius above its pilot), the
    certified success is drawn dash-dotted beside the planner's. A fourth axes, when given,
    shows the certifying radius ``q`` and the pilot radius ``q_tightened`` (dashed).
    """
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    groups = list(summary.groupby("beta", dropna=False, sort=True))
    certified = differs(summary, "planner_success_rate", "certified_success_rate")
    infinite_seen = False
    for i, (beta, group) in enumerate(groups):
        label = None if beta is None or np.isnan(beta) else f"β={beta:g}"
        shift = sideways(i, len(groups), summary.level)
        infinite_seen |= _plot_group(group.sort_values("level"), axes,
                                     colours[i % len(colours)], label, shift, certified)
    lo, hi = summary.level.min(), summary.level.max()
    for ax, (_, name, _) in zip(axes[:3], METRICS, strict=True):
        if name != "planner success rate":
            ax.plot([lo, hi], [lo, hi], color="0.6", ls=":", lw=1.2)
        ax.set_ylabel(name)
        ax.set_ylim(-0.03, 1.03)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("1 - α")
    if title:
        axes[0].set_title(title, fontsize=9)
    _summary_legends(axes, certified, infinite_seen)


def _summary_legends(axes, certified: bool, infinite_seen: bool) -> None:
    """The keys of :func:`plot_summary_column`'s panels."""
    handles, labels = axes[0].get_legend_handles_labels()
    keys = [Line2D([], [], color="0.6", ls=":", lw=1.2),
            Line2D([], [], color="0.3", marker="o", ms=4, markerfacecolor="none", ls="none")]
    key_labels = ["1 - α (the guarantee)", f"fewer than {FEW_PLANS} plans"]
    axes[0].legend(handles + keys, labels + key_labels, fontsize=7)
    success = []
    if certified:
        success.append((Line2D([], [], color="0.3", ls="-.", marker="D", ms=3),
                        "certified success"))
    if infinite_seen:
        success.append((Line2D([], [], color="0.3", marker="x", ls="none"),
                        "q infinite: no plan possible"))
    if success:
        axes[1].legend(*zip(*success, strict=True), fontsize=7)
    axes[2].legend([Line2D([], [], color="0.3", ls="-"), Line2D([], [], color="0.3", ls="--"),
                    keys[0]], ["tightened (ours)", "nominal baseline", key_labels[0]],
                   fontsize=7)
    if len(axes) > 3:
        axes[3].set_ylabel("radius")
        axes[3].grid(alpha=0.3)
        axes[3].legend([Line2D([], [], color="0.3", marker="o", ms=3),
                        Line2D([], [], color="0.3", ls="--")],
                       ["q (certifies)", "pilot q (tightens)"], fontsize=7)


def plot_summary(summary, systems: list[str] | None = None, caption: str | None = None):
    """One column per system (the paper's Figure), from a ``summary.csv`` table.

    A summary with several scores gets one column per system and score, side by side, with
    shared axes so that the scores compare at a glance. Bars are 95 % Wilson intervals. Each
    column's title names its system and score, and ``caption`` (the calibration method and
    size, :func:`~cct_drake.workflows.captions.config_caption`). A summary whose pilot
    radius differs from the certifying one (the deployment-matched method) gets a fourth
    row with both radii.
    """
    systems = systems or list(dict.fromkeys(summary.system))
    scores = list(dict.fromkeys(summary.score)) if "score" in summary else [None]
    columns = [(system, score) for system in systems for score in scores]
    n_rows = 4 if differs(summary[np.isfinite(column(summary, "q"))], "q",
                           "q_tightened") else 3
    fig, axes = plt.subplots(n_rows, len(columns), figsize=(4.2 * len(columns),
                                                            2.9 * n_rows), squeeze=False,
                             sharex=True, sharey="row")
    for c, (system, score) in enumerate(columns):
        rows = summary.system == system
        if score is not None:
            rows &= summary.score == score
        title = system if score is None else f"{system}, {score} score"
        plot_summary_column(summary[rows], axes[:, c], title=title)
    if caption:  # one method and size for every column, wrapped to the figure's width
        fig.suptitle(textwrap.fill(caption, 45 * len(columns)), fontsize=9)
    fig.tight_layout()
    return fig


def animate_execution(problem: PlanningProblem, nominal_states, radii, true_states,
                      interval_ms: int = 40, every: int = 2, dt: float | None = None,
                      caption: str | None = None):
    """An animation of a true execution moving against the nominal tube.

    Returns a ``matplotlib.animation.FuncAnimation``; save it with
    ``anim.save("run.gif", writer="pillow")`` (or an MP4 writer where ffmpeg exists).
    ``every`` keeps one frame per that many time steps; with the model's step ``dt`` (s) the
    title gives the time in seconds, else the step. ``caption`` (the calibration's score,
    method and size) heads the figure. The legend sits right of the workspace, inside the
    figure: a GIF is saved frame by frame, without the tight crop of a still picture.
    """
    from matplotlib.animation import FuncAnimation

    fig, ax = plt.subplots(figsize=(7, 5))
    if caption:
        fig.suptitle(caption, fontsize=8)
    plot_problem(problem, ax, margin=float(np.max(radii)) if np.size(radii) else 0.0)
    nominal = problem.positions(np.asarray(nominal_states))
    true = problem.positions(np.asarray(true_states))
    radii = np.broadcast_to(np.asarray(radii, dtype=float), (len(nominal),))
    ax.plot(nominal[:, 0], nominal[:, 1], color="tab:blue", lw=1, alpha=0.6, label="nominal")
    ball = CirclePatch(nominal[0], radii[0], color="tab:blue", alpha=0.2, label="tube now")
    ax.add_patch(ball)
    (trail,) = ax.plot([], [], color="tab:orange", lw=1.5, label="true so far")
    (robot,) = ax.plot([], [], marker="o", color="tab:orange", ls="none", label="robot")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)
    fig.tight_layout()  # makes room for the legend
    frames = [*range(0, len(nominal), every), len(nominal) - 1]

    def draw(t):
        ball.center, ball.radius = nominal[t], radii[t]
        trail.set_data(true[: t + 1, 0], true[: t + 1, 1])
        robot.set_data([true[t, 0]], [true[t, 1]])
        ax.set_title(f"t = {t * dt:.2f} s" if dt is not None else f"step {t}", fontsize=9)
        return ball, trail, robot

    return FuncAnimation(fig, draw, frames=frames, interval=interval_ms, blit=False)
