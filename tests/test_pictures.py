"""Every figure is drawn for a found, a not-found and a failed-certificate plan, and names
what it draws in its legend."""

import dataclasses
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
from PIL import Image

from cct_drake.config import load_config
from cct_drake.conformal import load_calibration
from cct_drake.viz import animate_execution, plot_comparison, plot_solve, plot_summary
from cct_drake.workflows.captions import calibration_caption, config_caption
from cct_drake.workflows.reproduction import Claim, quadrotor_claims
from cct_drake.workflows.solve import select_system, solve_problem

ROOT = Path(__file__).resolve().parents[1]
CONFIG = load_config(ROOT / "experiments" / "configs" / "dubins_quick.yaml")
CALIBRATION = load_calibration(ROOT / "experiments" / "calibrations" / "dubins_beta=0.05.json")


def _labels(ax) -> list[str]:
    legend = ax.get_legend()
    return [] if legend is None else [t.get_text() for t in legend.get_texts()]


@pytest.fixture(scope="module")
def found():
    system = select_system(CONFIG, 0.05)
    for seed in range(10):
        report = solve_problem(CONFIG, seed, 0.5, CALIBRATION, system)
        if report.evaluation is not None and report.evaluation.certificate.certified:
            return report
    pytest.fail("no certified plan in 10 problems")


def _failed_certificate(report):
    ev = report.evaluation
    cert = dataclasses.replace(ev.certificate, certified=False, reason="leaves the free set",
                               failed_step=5)
    return dataclasses.replace(report, evaluation=dataclasses.replace(ev, certificate=cert))


def _not_found():
    system = select_system(CONFIG, 0.05)
    return solve_problem(CONFIG, 0, 0.001, CALIBRATION, system)  # q infinite: no plan


def _capsule(report):
    """The same plan drawn with a capsule tube: each step's segment reaches back towards the
    start and the radius grows along the plan."""
    ev = report.evaluation
    cert = ev.certificate
    pos = report.problem.positions(cert.nominal_states)
    segments = np.stack([pos - 0.2 * (pos - pos[0]), pos], axis=1)
    radii = np.linspace(0.01, 0.3, len(pos))
    cert = dataclasses.replace(cert, segments=segments, radii=radii)
    return dataclasses.replace(report, evaluation=dataclasses.replace(ev, certificate=cert))


def test_solve_plot_found(found, tmp_path):
    fig = plot_solve(found, index=3)
    ax = fig.axes[0]
    labels = _labels(ax)
    for label in ("obstacle", "goal", "start", "nominal", "true", "tightened goal"):
        assert label in labels, labels
    assert any(lbl.startswith("tightened by ") for lbl in labels)
    assert any(lbl.startswith("tube (every") for lbl in labels)
    assert "problem 3" in ax.get_title() and "β=0.05" in ax.get_title()
    assert ax.get_xlabel() == "x" and ax.get_ylabel() == "y"
    goal = next(p for p in ax.patches if p.get_label() == "goal")
    ws = found.problem.workspace  # the goal is clipped to the workspace
    clip = goal.get_clip_path().get_fully_transformed_path().get_extents()
    corners = ax.transData.transform([[ws.xmin, ws.ymin], [ws.xmax, ws.ymax]])
    assert np.allclose(clip.get_points(), corners)
    fig.savefig(tmp_path / "found.png")
    plt.close(fig)


def test_solve_plot_failed_certificate_and_not_found(found, tmp_path):
    fig = plot_solve(_failed_certificate(found), index=3)
    assert "certificate fails" in _labels(fig.axes[0])
    assert "NOT certified" in fig.axes[0].get_title()
    fig.savefig(tmp_path / "failed.png")
    fig = plot_solve(_not_found(), index=0)
    assert "no plan" in fig.axes[0].get_title()
    assert {"obstacle", "goal", "start"} <= set(_labels(fig.axes[0]))
    fig.savefig(tmp_path / "none.png")
    plt.close("all")


def test_capsule_plot_draws_widths_and_tightened_obstacles(found, tmp_path):
    fig = plot_solve(_capsule(found))
    ax = fig.axes[0]
    assert any(lbl.startswith("tightened by the largest radius") for lbl in _labels(ax))
    capsules = [p for p in ax.patches if isinstance(p, plt.Polygon)]
    assert capsules, "capsules are drawn as shapes with a width"
    widths = [np.ptp(p.get_xy(), axis=0).min() for p in capsules]
    assert max(widths) > 0.5  # the last capsules are 2 x 0.3 wide
    fig.savefig(tmp_path / "capsule.png")
    plt.close(fig)


def _summary(n_found, q):
    rows = []
    for beta in (0.05, 0.2):
        for level, n, qq in zip((0.3, 0.6, 0.9), n_found, q, strict=True):
            rows.append({"system": "dubins", "beta": beta, "alpha": round(1 - level, 10),
                         "level": level, "n_problems": 50, "q": qq,
                         "coverage": np.nan if n == 0 else 0.8,
                         "planner_success_rate": n / 50,
                         "task_completion_rate": np.nan if n == 0 else 0.9,
                         "baseline_task_completion_rate": np.nan if n == 0 else 0.1,
                         "score": "full-state", "n_found": n, "n_baseline": n})
    return pd.DataFrame(rows)


def test_summary_figure_marks_intervals_few_plans_and_infinite_q(tmp_path):
    fig = plot_summary(_summary([40, 3, 0], [0.5, 1.0, np.inf]))
    coverage, success, completion = fig.axes[:3]
    assert {"β=0.05", "β=0.2", "1 - α (the guarantee)", "fewer than 10 plans"} <= set(
        _labels(coverage))
    assert "q infinite: no plan possible" in _labels(success)
    assert {"tightened (ours)", "nominal baseline"} <= set(_labels(completion))
    hollow = [line for line in coverage.get_lines()
              if line.get_markerfacecolor() == "none" and len(line.get_xdata())]
    assert hollow and all(list(line.get_xdata()) == [0.6] for line in hollow)
    assert coverage.collections, "Wilson intervals are drawn as error bars"
    # The level with an infinite q is not drawn as a success of 0.
    drawn = [x for line in success.get_lines() if line.get_marker() == "o"
             for x in line.get_xdata()]
    assert 0.9 not in drawn
    fig.savefig(tmp_path / "figure.png")
    plt.close(fig)


def test_summary_figure_without_any_plan():
    fig = plot_summary(_summary([0, 0, 0], [np.inf, np.inf, np.inf]))
    assert "q infinite: no plan possible" in _labels(fig.axes[1])
    plt.close(fig)


def test_comparison_figure_names_planners_line_styles_and_effort(tmp_path):
    rows = []
    for planner in ("rrt", "trajopt", "rrt+trajopt"):
        for beta in (0.05, 0.1):
            for alpha in (0.5, 0.3, 0.1):
                rows.append({"planner": planner, "system": "dubins", "beta": beta,
                             "alpha": alpha, "n_problems": 6, "planner_success_rate": 0.5,
                             "task_completion_rate": 1.0, "coverage": 1.0,
                             "median_planning_time_s": 0.01, "p90_planning_time_s": 0.02,
                             "mean_control_effort": 2.0, "mean_path_length": 20.0,
                             "mean_min_clearance": 1.0, "fallback_count": 0})
    fig = plot_comparison(pd.DataFrame(rows))
    labels = _labels(fig.axes[0])
    assert {"rrt", "trajopt", "rrt+trajopt", "β=0.05", "β=0.1",
            "1 - α (the guarantee)"} <= set(labels)
    assert "mean control effort" in [ax.get_ylabel() for ax in fig.axes]
    xs = {tuple(np.round(line.get_xdata(), 4)) for line in fig.axes[1].get_lines()}
    assert len(xs) >= 3, "each planner's points are shifted to stay visible"
    fig.savefig(tmp_path / "compare.png")
    plt.close(fig)


def test_animation_has_time_in_seconds_and_a_legend(found, tmp_path):
    cert, ev = found.evaluation.certificate, found.evaluation
    anim = animate_execution(found.problem, cert.nominal_states, cert.radii, ev.true_states,
                             every=40, dt=found.dt)
    path = tmp_path / "run.gif"
    anim.save(path, writer="pillow")
    ax = anim._fig.axes[0]
    assert ax.get_title().endswith(" s")
    assert {"nominal", "tube now", "true so far", "robot"} <= set(_labels(ax))
    assert Image.open(path).n_frames > 1
    plt.close("all")


def test_report_says_na_when_every_level_has_few_plans():
    s = pd.DataFrame({"level": [0.3, 0.9], "coverage": [1.0, np.nan],
                      "planner_success_rate": [0.06, 0.0], "task_completion_rate": [1.0, np.nan],
                      "baseline_task_completion_rate": [0.3, np.nan], "n_found": [3, 0]})
    claims = quadrotor_claims(s)
    assert claims[0].holds is True and claims[0].verdict() == "n/a (3 plans)"
    assert claims[1].verdict() == "**no**"  # planner success rests on problems, not plans
    many = s.assign(n_found=[30, 0])
    assert quadrotor_claims(many)[0].verdict() == "yes"


def test_report_verdict_is_na_on_few_plans():
    assert Claim("dubins", "p", "m", True, plans=3).verdict() == "n/a (3 plans)"
    assert Claim("dubins", "p", "m", False, plans=9).verdict() == "n/a (9 plans)"
    assert Claim("dubins", "p", "m", True, plans=10).verdict() == "yes"
    assert Claim("dubins", "p", "m", False).verdict() == "**no**"
    assert Claim("dubins", "p", "m", None, plans=2).verdict() == "n/a"


def test_solve_writes_its_plot_and_animation(tmp_path, monkeypatch):
    """The GIF keeps one frame per ``ceil(steps / ANIMATION_FRAMES)`` steps, and the last; a
    cap of 12 frames instead of 60 renders five times fewer frames and checks the same wiring."""
    import json

    from typer.testing import CliRunner

    from cct_drake import cli
    from cct_drake.cli import solve

    monkeypatch.setattr(solve, "ANIMATION_FRAMES", 12)
    plot, gif = tmp_path / "solve.png", tmp_path / "run.gif"  # problem 0 has a plan at 0.5
    report = tmp_path / "solve.json"
    result = CliRunner().invoke(cli.app, [
        "solve", str(ROOT / "experiments" / "configs" / "dubins_quick.yaml"), "--seed", "0",
        "--alpha", "0.5", "--beta", "0.05", "--calibration",
        str(ROOT / "experiments" / "calibrations" / "dubins_beta=0.05.json"),
        "--plot", str(plot), "--animate", str(gif), "--json", str(report)])
    assert result.exit_code == 0, result.output
    assert plot.stat().st_size > 10_000
    n_steps = len(json.loads(report.read_text())["nominal_states"])
    every = -(-n_steps // 12)
    assert every > 1  # the cap thins this plan's frames
    assert Image.open(gif).n_frames == len([*range(0, n_steps, every), n_steps - 1]) > 10


def _drawn_inside(fig, artist) -> bool:
    """Whether ``artist`` lies within the figure as drawn (nothing cut off)."""
    fig.canvas.draw()
    box, page = artist.get_window_extent(), fig.bbox
    return (box.x0 >= page.x0 - 1 and box.y0 >= page.y0 - 1 and box.x1 <= page.x1 + 1
            and box.y1 <= page.y1 + 1)


def test_the_animation_legend_is_inside_the_gif_and_the_frames_are_counted(found, tmp_path):
    cert, ev = found.evaluation.certificate, found.evaluation
    caption = calibration_caption(CALIBRATION, 0.5)
    anim = animate_execution(found.problem, cert.nominal_states, cert.radii, ev.true_states,
                             every=40, dt=found.dt, caption=caption)
    path = tmp_path / "run.gif"
    anim.save(path, writer="pillow")
    fig = anim._fig
    assert _drawn_inside(fig, fig.axes[0].get_legend())
    assert fig._suptitle.get_text() == caption
    assert "full-state score, sup-over-plans, n=" in caption
    n_steps = len(cert.nominal_states)
    assert Image.open(path).n_frames == len([*range(0, n_steps, 40), n_steps - 1])
    plt.close("all")


def test_the_solve_plot_names_score_method_and_calibration_size(found):
    fig = plot_solve(found, index=3, caption=calibration_caption(CALIBRATION, 0.5))
    title = fig.axes[0].get_title()
    assert f"full-state score, sup-over-plans, n={CALIBRATION.n}" in title
    plt.close(fig)


def _matched_summary():
    """A deployment-matched-looking summary: the pilot radius below the certifying one, and
    fewer plans certified than returned."""
    s = _summary([40, 30, 20], [0.5, 1.0, 2.0])
    return s.assign(q_tightened=s.q * 0.9, n_certified=s.n_found // 2,
                    certified_success_rate=s.n_found / 2 / 50)


def test_summary_titles_name_score_and_calibration_and_show_what_matched_chose(tmp_path):
    config = CONFIG.updated({"calibration": {"method": "deployment-matched"}})
    caption = config_caption(config)
    assert caption.startswith("deployment-matched, 50 calibration problems (pilot ")
    fig = plot_summary(_matched_summary(), caption=caption)
    assert len(fig.axes) == 4  # a radius panel: the pilot beside the certifying radius
    assert fig.axes[0].get_title() == "dubins, full-state score"
    assert " ".join(fig._suptitle.get_text().split()) == caption  # wrapped to the width
    assert _drawn_inside(fig, fig._suptitle)
    assert "certified success" in _labels(fig.axes[1])
    assert {"q (certifies)", "pilot q (tightens)"} <= set(_labels(fig.axes[3]))
    fig.savefig(tmp_path / "matched.png")
    plt.close(fig)
    paper = plot_summary(_summary([40, 3, 0], [0.5, 1.0, 2.0]), caption=config_caption(CONFIG))
    assert len(paper.axes) == 3 and "certified success" not in _labels(paper.axes[1])
    assert paper._suptitle.get_text() == "sup-over-plans, 50 calibration problems"
    plt.close(paper)


def test_crosses_of_infinite_q_are_side_by_side():
    fig = plot_summary(_summary([40, 3, 0], [0.5, np.inf, np.inf]))
    crosses = [line for line in fig.axes[1].get_lines() if line.get_marker() == "x"]
    assert len(crosses) == 2  # one per true system
    xs = [tuple(np.round(line.get_xdata(), 6)) for line in crosses]
    assert xs[0] != xs[1] and all(abs(a - b) > 0.01 for a, b in zip(*xs, strict=True))
    plt.close(fig)


def test_comparison_figure_has_wilson_bars_n_per_point_a_note_and_a_title(tmp_path):
    rows = []
    for planner in ("rrt", "trajopt"):
        for alpha, found in ((0.5, 4), (0.1, 2)):
            rows.append({"planner": planner, "system": "dubins", "beta": 0.05, "alpha": alpha,
                         "level": 1 - alpha, "score": "full-state", "n_problems": 6,
                         "n_found": found, "planner_success_rate": found / 6,
                         "certified_success_rate": found / 6 - 1 / 6,
                         "task_completion_rate": 1.0, "coverage": 0.5,
                         "median_planning_time_s": 0.01, "mean_control_effort": 2.0})
    fig = plot_comparison(pd.DataFrame(rows), caption=config_caption(CONFIG))
    coverage, success = fig.axes[:2]
    assert coverage.collections, "Wilson intervals are drawn as error bars"
    assert sorted(t.get_text() for t in coverage.texts) == ["2", "2", "4", "4"]  # n_found
    assert {t.get_text() for t in success.texts} == {"6"}  # n_problems
    note = " ".join(t.get_text() for t in fig.texts)
    assert "shifted sideways" in note and "Wilson" in note
    assert _drawn_inside(fig, fig.texts[0])
    suptitle = fig._suptitle.get_text()
    assert "full-state score" in suptitle and "sup-over-plans, 50 calibration problems" in suptitle
    assert "certified success" in _labels(coverage)
    fig.savefig(tmp_path / "compare.png")
    plt.close(fig)
