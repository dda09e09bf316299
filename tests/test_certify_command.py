"""``cct-drake certify`` and ``tube_radii``: a plan made by anything, certified by the shared
certificate, agrees with the certificate ``solve`` computes; the radii it reports let an
independent (shapely) check reach the same verdict for every shipped score; ``solve`` with a
recorded calibration plans and certifies and reports no execution.

The calibrations are recorded ones (:mod:`cct_drake.workflows.recorded_calibration`), made
from the executions of the package's own true system, so no simulator stands behind them.
"""

import json
import math

import numpy as np
import pytest
import shapely
import yaml
from shapely.geometry import LineString, Point
from typer.testing import CliRunner

from cct_drake import load_config
from cct_drake.cli import app
from cct_drake.conformal import save_calibrations
from cct_drake.workflows import build
from cct_drake.workflows.plan_certificate import certify_plan, read_plan
from cct_drake.workflows.plan_export import export_plans, read_export, write_export
from cct_drake.workflows.recorded_calibration import calibrate_recorded, executions_from_system
from cct_drake.workflows.solve import solve_problem
from tests.test_recorded import CONFIG


def _recorded(root, config_dict: dict, label: str):
    """A config file and its recorded calibration file, made from ``label``'s executions."""
    config_path = root / "config.yaml"
    config_path.write_text(yaml.safe_dump(config_dict))
    config = load_config(config_path)
    write_export(root / "export", config, export_plans(config, workers=1, progress=False))
    plans = read_export(root / "export", config)
    executions = root / "executions.jsonl"
    executions.write_text("".join(json.dumps(r) + "\n"
                                  for r in executions_from_system(config, plans, label)))
    calibrations = calibrate_recorded(config, root / "export", executions)
    cal_path = root / "cal.json"
    save_calibrations(cal_path, list(calibrations.values()))
    return config_path, config, cal_path, calibrations, root


@pytest.fixture(scope="module")
def dubins(tmp_path_factory):
    return _recorded(tmp_path_factory.mktemp("dubins"), CONFIG, "beta=0.1")


@pytest.fixture(scope="module")
def quadrotor(tmp_path_factory):
    from cct_drake.config import load_config as load

    quick = load("experiments/configs/quadrotor_quick.yaml").model_dump(mode="json")
    quick["calibration"].update(n_problems=6, plans_per_problem=2)
    # a fifth of the shipped 75000 RRT iterations: a search that fails (most, on the tightened
    # problems) gives up sooner; the 100 plans still hold both verdicts (5 certified, 4 at 75000)
    quick["planner"].update(max_iterations=15000)
    return _recorded(tmp_path_factory.mktemp("quad"), quick, "quadrotor")


def _plans(config, n_problems: int, alpha: float, calibration):
    """``5 * n_problems`` plans on test problems, certified or not: the planner's on the
    tightened problem and on the original one, that plan cut short, with noisy controls, and
    random controls (a plan "made by anything")."""
    nominal = build.nominal_model(config.system)
    planner = build.make_planner(config.planner, nominal)
    rng = np.random.default_rng(0)
    out = []
    for index in range(n_problems):
        problem = build.sample_problem(config, "test", index)
        tightened = planner.plan(calibration.tighten(problem, alpha), rng)
        plain = planner.plan(problem, rng)
        base = next((p.controls for p in (tightened, plain) if p.found), None)
        if base is None:
            base = nominal.control_mid + np.zeros((50, nominal.control_dim))
        span = nominal.control_upper - nominal.control_lower
        noisy = np.clip(base + 0.2 * span * rng.standard_normal(base.shape),
                        nominal.control_lower, nominal.control_upper)
        random = rng.uniform(nominal.control_lower, nominal.control_upper, base.shape)
        candidates = [tightened.controls, plain.controls, base[: max(1, len(base) // 2)],
                      noisy, random]
        out += [(problem, c if c is not None else base) for c in candidates]
    return out


def _agree(setup, tmp_path, n_problems, alpha):
    _, config, cal_path, calibrations, _ = setup
    nominal = build.nominal_model(config.system)
    first = calibrations[("recorded", config.calibration.score[0].name)]
    verdicts = []
    for k, (problem, controls) in enumerate(_plans(config, n_problems, alpha, first)):
        path = tmp_path / f"plan{k}.json"
        path.write_text(json.dumps({"problem": problem.to_dict(),
                                    "x_init": problem.x_init.tolist(),
                                    "controls": np.asarray(controls).tolist()}))
        read_problem, read_controls = read_plan(path, config)
        report = certify_plan(config, cal_path, read_problem, read_controls, alpha)
        solved = first.certify(controls, problem, nominal, alpha)  # as solve certifies
        assert report.certificate.certified == solved.certified
        assert report.certificate.failed_step == solved.failed_step
        assert np.array_equal(report.certificate.radii, solved.radii)
        verdicts.append(solved.certified)
    assert len(verdicts) >= 100
    assert 0 < sum(verdicts) < len(verdicts)  # both verdicts occur: the agreement says something


@pytest.mark.slow
def test_certify_agrees_with_solves_certificate_on_dubins_plans(dubins, tmp_path):
    _agree(dubins, tmp_path, 20, 0.5)


@pytest.mark.slow
def test_certify_agrees_with_solves_certificate_on_quadrotor_plans(quadrotor, tmp_path):
    _agree(quadrotor, tmp_path, 20, 0.5)


def _shapely_verdict(problem: dict, radii, segments) -> tuple[bool, float]:
    """Whether every disc (capsule) of the tube lies in the free set and the last in the goal,
    from the JSON alone; with the smallest slack, to leave out exact ties."""
    xmin, ymin, xmax, ymax = problem["workspace"]
    goal = Point(problem["goal"]["center"])
    slack = math.inf
    for r, (a, b) in zip(radii, segments, strict=True):
        shape = Point(a) if a == b else LineString([a, b])
        box = shapely.box(xmin + r, ymin + r, xmax - r, ymax - r)
        inside = box.covers(shape) if xmin + r < xmax - r and ymin + r < ymax - r else False
        wall = min(min(p[0] - xmin, xmax - p[0], p[1] - ymin, ymax - p[1]) for p in (a, b)) - r
        slack = min(slack, abs(wall))
        if not inside:
            return False, slack
        for ox, oy, orad in problem["obstacles"]:
            gap = shape.distance(Point(ox, oy)) - orad - r
            slack = min(slack, abs(gap))
            if gap < 0:
                return False, slack
    a, b = segments[-1]
    reach = max(Point(a).distance(goal), Point(b).distance(goal)) + radii[-1]
    slack = min(slack, abs(problem["goal"]["radius"] - reach))
    return reach <= problem["goal"]["radius"], slack


@pytest.mark.slow
def test_tube_radii_give_an_independent_shapely_check_the_same_verdict(dubins, tmp_path):
    _, config, cal_path, calibrations, _ = dubins
    nominal = build.nominal_model(config.system)
    scores = [spec.name for spec in config.calibration.score]
    assert set(scores) == {"full-state", "position", "time-normalized",
                           "displacement-normalized", "displacement-capsule"}
    plans = [plan for name in scores  # plans tightened by each score, so each certifies some
             for plan in _plans(config, 4, 0.5, calibrations[("recorded", name)])]
    checked = {name: [] for name in scores}
    for k, (problem, controls) in enumerate(plans):
        path = tmp_path / f"plan{k}.json"
        path.write_text(json.dumps({"problem": problem.to_dict(),
                                    "controls": np.asarray(controls).tolist()}))
        document = certify_plan(config, cal_path, *read_plan(path, config), 0.5).to_dict()
        for name in scores:
            cert = calibrations[("recorded", name)].certify(controls, problem, nominal, 0.5)
            if cert.failed_set not in (None, "free", "goal"):
                continue  # a bound or a length: not a containment question
            verdict, slack = _shapely_verdict(document["problem"], document["tube_radii"][name],
                                              document["tube_segments"][name])
            if slack > 1e-9:
                assert verdict == cert.certified, (k, name)
                checked[name].append(verdict)
    for name, verdicts in checked.items():
        assert len(verdicts) >= 50, name
        assert any(verdicts) and not all(verdicts), name


def test_solve_with_a_recorded_calibration_reports_no_execution(dubins, tmp_path):
    config_path, config, cal_path, calibrations, _ = dubins
    cal = calibrations[("recorded", "full-state")]
    from cct_drake.workflows.solve import calibration_for_solve

    loaded, system = calibration_for_solve(cal_path, config, config.planner, None)
    assert system.label == "recorded"
    report = next(r for r in (solve_problem(config, i, 0.5, loaded, system) for i in range(10))
                  if r.plan.found)
    document = report.to_dict()
    assert document["true_states"] is None
    assert document["covered"] is None and document["task_completed"] is None
    assert document["certified"] == cal.certify(report.plan.controls, report.problem,
                                                build.nominal_model(config.system), 0.5).certified
    index = next(i for i in range(10) if solve_problem(config, i, 0.5, loaded, system).plan.found)
    out = tmp_path / "solve.json"
    result = CliRunner().invoke(app, ["solve", str(config_path), "--problem", str(index),
                                      "--alpha", "0.5", "--calibration", str(cal_path),
                                      "--json", str(out)])
    assert result.exit_code == 0, result.output
    written = json.loads(out.read_text())
    assert written["true_states"] is None and written["covered"] is None
    horizon_states = len(written["nominal_states"])
    assert set(written["tube_radii"]) == {s.name for s in config.calibration.score}
    assert all(len(r) == horizon_states for r in written["tube_radii"].values())


def test_certify_exit_codes_and_bad_plans(dubins, tmp_path):
    config_path, config, cal_path, calibrations, root = dubins
    lines = root / "export" / "plans.jsonl"
    line = next(t for t in lines.read_text().splitlines() if json.loads(t)["controls"])
    plan = tmp_path / "plan.json"
    plan.write_text(line)
    expected = calibrations[("recorded", "full-state")].certify(
        json.loads(line)["controls"], build.sample_problem(config, "calibration",
                                                           json.loads(line)["problem_index"]),
        build.nominal_model(config.system), 0.5).certified
    run = CliRunner().invoke(app, ["certify", str(config_path), "--calibration", str(cal_path),
                                   "--plan", str(plan), "--alpha", "0.5"])
    assert run.exit_code == (0 if expected else 1), run.output
    bad = {"not json": "{", "no controls": '{"problem": {}}',
           "null controls": json.dumps({**json.loads(line), "controls": None}),
           "wrong control width": json.dumps({**json.loads(line), "controls": [[0, 0]]}),
           "NaN control": json.dumps({**json.loads(line), "controls": [[float("nan")]]}),
           "bad problem": json.dumps({"problem": {"workspace": 1}, "controls": [[0.0]]}),
           "x_init disagrees": json.dumps({**json.loads(line), "x_init": [0, 0, 0]})}
    for name, text in bad.items():
        plan.write_text(text)
        run = CliRunner().invoke(app, ["certify", str(config_path), "--calibration",
                                       str(cal_path), "--plan", str(plan), "--alpha", "0.5"])
        assert run.exit_code == 2, (name, run.output)
        assert len(run.stderr.strip().splitlines()) == 1, (name, run.stderr)
