"""Pictures of problems, tubes, certificates and experiment summaries (matplotlib).

Every function draws on a given axes (or makes a figure) and returns the figure; nothing is
shown or saved here, so the CLI, notebooks and tests decide what to do with it.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Circle as CirclePatch
from matplotlib.patches import Rectangle

from cct_drake.problems import PlanningProblem

TIGHT_STYLE = {"fill": False, "linestyle": "--", "linewidth": 1.0}


def _axes(ax):
    if ax is None:
        fig, ax = plt.subplots(figsize=(5.5, 5.5))
        return fig, ax
    return ax.figure, ax


def plot_problem(problem: PlanningProblem, ax=None, margin: float | None = None):
    """Workspace, obstacles, start and goal; with ``margin``, the tightened sets over them.

    ``margin`` defaults to the problem's largest margin (none for an original problem).
    """
    fig, ax = _axes(ax)
    ws = problem.workspace
    margin = float(problem.tube.offsets.max()) if margin is None else margin
    ax.add_patch(Rectangle((ws.xmin, ws.ymin), ws.width, ws.height, fill=False, color="k"))
    for obs in problem.obstacles:
        ax.add_patch(CirclePatch(obs.center, obs.radius, color="0.35", zorder=2))
    goal = problem.goal
    ax.add_patch(CirclePatch(goal.center, goal.radius, color="tab:green", alpha=0.25))
    if margin > 0:
        if ws.width > 2 * margin and ws.height > 2 * margin:
            ax.add_patch(Rectangle((ws.xmin + margin, ws.ymin + margin), ws.width - 2 * margin,
                                   ws.height - 2 * margin, color="tab:red", **TIGHT_STYLE))
        for obs in problem.obstacles:
            ax.add_patch(CirclePatch(obs.center, obs.radius + margin, color="tab:red",
                                     **TIGHT_STYLE))
        if goal.radius > margin:
            ax.add_patch(CirclePatch(goal.center, goal.radius - margin, color="tab:green",
                                     **TIGHT_STYLE))
    start = problem.positions(problem.x_init)
    ax.plot(*start, marker="o", color="tab:blue", zorder=5, label="start")
    pad = 0.05 * max(ws.width, ws.height)
    ax.set_xlim(ws.xmin - pad, ws.xmax + pad)
    ax.set_ylim(ws.ymin - pad, ws.ymax + pad)
    ax.set_aspect("equal")
    return fig


def plot_tube(problem: PlanningProblem, nominal_states, radii, ax=None, every: int = 5,
              true_states=None, segments=None):
    """A nominal trajectory with its balls (every ``every``-th step) and true executions.

    ``segments`` (``(T + 1, 2, 2)``, a certificate's ``segments``) draws a capsule tube: the
    balls at both ends of each step's segment and the segment between them.
    """
    fig, ax = _axes(ax)
    pos = problem.positions(np.asarray(nominal_states))
    radii = np.broadcast_to(np.asarray(radii, dtype=float), (len(pos),))
    ends = pos[:, None, :] if segments is None else np.asarray(segments, dtype=float)
    for t in [*list(range(0, len(pos), every)), len(pos) - 1]:
        capsule = bool(np.ptp(ends[t], axis=0).any())
        if np.isfinite(radii[t]) and radii[t] > 0:
            for end in ends[t] if capsule else ends[t][:1]:
                ax.add_patch(CirclePatch(end, radii[t], color="tab:blue", alpha=0.08, lw=0))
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


def plot_solve(report, ax=None):
    """The picture of one ``cct-drake solve`` run: problem, tightening, tube and verdict.

    The tightened sets are drawn when the tube has one radius for every step (the paper's
    scores); a per-step tube is shown by its balls only.
    """
    fig, ax = _axes(ax)
    q = report.q if np.isfinite(report.q) else 0.0
    ev = report.evaluation
    constant = ev is None or np.ptp(ev.certificate.radii) == 0
    margin = (float(ev.certificate.radii[0]) if ev is not None else q) if constant else 0.0
    plot_problem(report.problem, ax, margin=margin)
    if ev is not None:
        cert = ev.certificate
        plot_tube(report.problem, cert.nominal_states, cert.radii, ax, true_states=ev.true_states,
                  segments=cert.segments)
        if not cert.certified and cert.failed_step is not None:
            p = report.problem.positions(cert.nominal_states[cert.failed_step])
            ax.plot(*p, marker="x", color="red", ms=10, mew=2, label="certificate fails")
        verdict = "certified" if cert.certified else f"NOT certified: {cert.reason}"
        outcome = "task completed" if ev.task_completed else "task failed"
        title = f"{verdict}; {outcome}"
    else:
        title = f"no plan ({report.plan.status.value})"
    ax.set_title(f"{report.plan.planner}, 1-α={1 - report.alpha:.2g}, q={q:.3g}\n{title}",
                 fontsize=9)
    ax.legend(loc="upper right", fontsize=7)
    return fig


METRICS = [
    ("coverage", "empirical coverage"),
    ("planner_success_rate", "planner success rate"),
    ("task_completion_rate", "task-completion rate"),
]


def plot_summary_column(summary, axes, title: str | None = None):
    """The paper's figure column for one system: coverage, success and task completion.

    One colour per true system (beta); the ``1 - α`` diagonal in grey; the nominal baseline's
    task completion dashed in the same colour.
    """
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    groups = list(summary.groupby("beta", dropna=False, sort=True))
    for i, (beta, group) in enumerate(groups):
        g = group.sort_values("level")
        colour = colours[i % len(colours)]
        label = "" if beta is None or np.isnan(beta) else f"β={beta:g}"
        for ax, (col, _) in zip(axes, METRICS, strict=True):
            ax.plot(g.level, g[col], marker="o", ms=3, color=colour, label=label or None)
        axes[2].plot(g.level, g.baseline_task_completion_rate, ls="--", color=colour, lw=1)
    for ax, (_, name) in zip(axes, METRICS, strict=True):
        lo, hi = summary.level.min(), summary.level.max()
        if name != "planner success rate":
            ax.plot([lo, hi], [lo, hi], color="0.6", ls="--", lw=1)
        ax.set_ylabel(name)
        ax.set_ylim(-0.03, 1.03)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("1 - α")
    if title:
        axes[0].set_title(title)
    if any(label.get_label() and not label.get_label().startswith("_")
           for label in axes[0].get_lines()):
        axes[0].legend(fontsize=7)


def plot_summary(summary, systems: list[str] | None = None):
    """One column per system (the paper's Figure), from a ``summary.csv`` table.

    A summary with several scores gets one column per system and score, side by side, with
    shared axes so that the scores compare at a glance.
    """
    systems = systems or list(dict.fromkeys(summary.system))
    scores = list(dict.fromkeys(summary.score)) if "score" in summary else [None]
    columns = [(system, score) for system in systems for score in scores]
    fig, axes = plt.subplots(3, len(columns), figsize=(4.2 * len(columns), 8.5), squeeze=False,
                             sharex=True, sharey="row")
    for c, (system, score) in enumerate(columns):
        rows = summary.system == system
        if score is not None:
            rows &= summary.score == score
        title = system if len(scores) == 1 else f"{system}, {score} score"
        plot_summary_column(summary[rows], axes[:, c], title=title)
    fig.tight_layout()
    return fig


def animate_execution(problem: PlanningProblem, nominal_states, radii, true_states,
                      interval_ms: int = 40, every: int = 2):
    """An animation of a true execution moving against the nominal tube.

    Returns a ``matplotlib.animation.FuncAnimation``; save it with
    ``anim.save("run.gif", writer="pillow")`` (or an MP4 writer where ffmpeg exists).
    ``every`` keeps one frame per that many time steps.
    """
    from matplotlib.animation import FuncAnimation

    fig, ax = plt.subplots(figsize=(5, 5))
    plot_problem(problem, ax, margin=float(np.max(radii)) if np.size(radii) else 0.0)
    nominal = problem.positions(np.asarray(nominal_states))
    true = problem.positions(np.asarray(true_states))
    radii = np.broadcast_to(np.asarray(radii, dtype=float), (len(nominal),))
    ax.plot(nominal[:, 0], nominal[:, 1], color="tab:blue", lw=1, alpha=0.6)
    ball = CirclePatch(nominal[0], radii[0], color="tab:blue", alpha=0.2)
    ax.add_patch(ball)
    (trail,) = ax.plot([], [], color="tab:orange", lw=1.5)
    (robot,) = ax.plot([], [], marker="o", color="tab:orange")
    frames = [*range(0, len(nominal), every), len(nominal) - 1]

    def draw(t):
        ball.center, ball.radius = nominal[t], radii[t]
        trail.set_data(true[: t + 1, 0], true[: t + 1, 1])
        robot.set_data([true[t, 0]], [true[t, 1]])
        ax.set_title(f"t = {t}", fontsize=9)
        return ball, trail, robot

    return FuncAnimation(fig, draw, frames=frames, interval=interval_ms, blit=False)


def plot_comparison(summary):
    """Coverage, success, task completion and median planning time against ``1 - α``.

    One colour per planner, one line style per true system (beta).
    """
    panels = [("coverage", "empirical coverage"), ("planner_success_rate", "planner success"),
              ("task_completion_rate", "task completion"),
              ("median_planning_time_s", "median planning time [s]")]
    fig, axes = plt.subplots(1, 4, figsize=(16, 3.8))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    styles = ["-", "--", ":", "-."]
    betas = sorted(summary.beta.dropna().unique())
    for p, (planner, by_planner) in enumerate(summary.groupby("planner", sort=False)):
        for beta, group in by_planner.groupby("beta", dropna=False):
            g = group.sort_values("alpha", ascending=False)
            known = beta in betas  # systems without a beta get the solid line
            style = styles[betas.index(beta) % len(styles)] if known else "-"
            label = planner if not known or beta == betas[0] else None
            for ax, (col, _) in zip(axes, panels, strict=True):
                ax.plot(1 - g.alpha, g[col], style, marker="o", ms=3, color=colours[p],
                        label=label)
    for ax, (col, name) in zip(axes, panels, strict=True):
        ax.set_xlabel("1 - α")
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
        if col == "median_planning_time_s":
            ax.set_yscale("log")
        else:
            ax.set_ylim(-0.03, 1.03)
    lo, hi = 1 - summary.alpha.max(), 1 - summary.alpha.min()
    axes[0].plot([lo, hi], [lo, hi], color="0.6", ls="--", lw=1)
    axes[0].legend(fontsize=7)
    if len(betas) > 1:
        axes[0].set_title("line style: β = " + ", ".join(f"{b:g}" for b in betas), fontsize=8)
    fig.tight_layout()
    return fig
