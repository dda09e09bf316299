"""Calibrating from recorded executions: export-plans, the executions file, calibrate --plans.

Known answer first: executions recorded from the package's own true system (a slowdown, and a
gain error with heading drift and noise executed twice per plan) give, through the file, the
calibration ``calibrate`` makes with that system, bit for bit. Then every rule of the
executions file: each bad file is a one-line error with exit code 2 and writes nothing, an
aborted run and a missing one under ``--missing infinite`` score ``+inf`` and are kept.
"""

import csv
import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from cct_drake import load_config
from cct_drake.cli import app
from cct_drake.conformal import load_calibrations
from cct_drake.workflows.calibration import calibrate_scores
from cct_drake.workflows.plan_export import Plan, PlanSet, export_plans, read_export, write_export
from cct_drake.workflows.recorded import ExecutionsError, Model, read_executions
from cct_drake.workflows.recorded_calibration import calibrate_recorded, executions_from_system

CONFIG = {
    "seed": 3,
    "system": {"name": "dubins", "dt": 0.1, "betas": [0.1],
               "true_systems": [{"turn_gain": 0.8, "heading_drift": 0.02, "noise_std": 0.05}],
               "noise_draws_per_plan": 2},
    "problems": {"workspace": [0.0, 0.0, 25.0, 25.0], "n_obstacles": 5,
                 "obstacle_radius": [1.0, 3.0], "goal_radius": 5.0, "min_goal_distance": 15.0,
                 "horizon": 500},
    "planner": {"name": "rrt", "max_iterations": 2000, "hold_steps": [1, 20]},
    "calibration": {"n_problems": 10, "plans_per_problem": 2,
                    "score": ["full-state", "position",
                              {"name": "time-normalized", "norm": "position",
                               "profile": "fitted"},
                              "displacement-normalized", "displacement-capsule"]},
    "evaluation": {"n_problems": 4, "alphas": [0.5, 0.2]},
}


def _run(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def _jsonl(path, records):
    path.write_text("".join(json.dumps(r) + "\n" for r in records))
    return path


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    """The config file, its export and the slowdown's executions of it (JSON Lines)."""
    root = tmp_path_factory.mktemp("recorded")
    config_path = root / "config.yaml"
    config_path.write_text(yaml.safe_dump(CONFIG))
    config = load_config(config_path)
    export = root / "export"
    write_export(export, config, export_plans(config, workers=1, progress=False))
    plans = read_export(export, config)
    records = executions_from_system(config, plans, "beta=0.1")
    return SimpleNamespace(config_path=config_path, config=config, export=export, plans=plans,
                           records=records)


def test_export_lines_carry_the_issue_keys_and_nominal_rollouts(setup):
    export, plans = setup.export, setup.plans
    lines = [json.loads(t) for t in (export / "plans.jsonl").read_text().splitlines()]
    keys = {"plan_id", "problem_index", "plan_index", "problem", "dt", "x_init", "controls",
            "nominal_states", "state_names", "control_names"}
    assert all(keys <= set(line) for line in lines)
    assert len({line["plan_id"] for line in lines}) == len(lines)
    solved = [line for line in lines if line["controls"] is not None]
    assert len(solved) >= 10  # 10 problems, 2 plans each when found
    manifest = json.loads((export / "manifest.json").read_text())
    assert manifest["identity"]["true_system"]["name"] == "recorded"
    assert manifest["identity"]["true_system"]["plans_sha256"] == plans.sha256
    assert manifest["config"]["seed"] == 3
    first = solved[0]
    assert len(first["nominal_states"]) == len(first["controls"]) + 1
    assert first["state_names"] == ["x", "y", "theta"]


@pytest.mark.parametrize("label", ["beta=0.1", "gain=0.8_drift=0.02_noise=0.05"])
def test_the_file_route_is_calibrate_bit_for_bit(setup, tmp_path, label):
    config, export, plans, records = setup.config, setup.export, setup.plans, setup.records
    from cct_drake.workflows.systems import true_systems

    assert label in [s.label for s in true_systems(config.system)]
    records = executions_from_system(config, plans, label)
    path = _jsonl(tmp_path / "executions.jsonl", records)
    simulated = calibrate_scores(config, workers=1, progress=False)
    for pac in (None, 0.1):
        cfg = config if pac is None else config.updated({"calibration": {"pac_delta": pac}})
        sim = simulated if pac is None else calibrate_scores(cfg, workers=1, progress=False)
        recorded = calibrate_recorded(cfg, export, path)
        for spec in config.calibration.score:
            a, b = recorded[("recorded", spec.name)], sim[(label, spec.name)]
            assert np.array_equal(a.scores, b.scores), spec.name
            for alpha in (0.5, 0.2, 0.1):
                assert a.q(alpha) == b.q(alpha)
            assert a.identity["true_system"]["name"] == "recorded"
            assert a.identity["method"].get("pac_delta") == pac


def test_times_on_the_grid_and_csv_give_the_same_scores(setup, tmp_path):
    config, export, records = setup.config, setup.export, setup.records
    base = calibrate_recorded(config, export, _jsonl(tmp_path / "a.jsonl", records))
    timed = [{**r, "times": (np.arange(len(r["states"])) * 0.1).tolist()} for r in records]
    with_times = calibrate_recorded(config, export, _jsonl(tmp_path / "b.jsonl", timed))
    path = tmp_path / "c.csv"
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["plan_id", "step", "theta", "x", "y"])  # any column order
        for r in records:
            for k, (x, y, th) in enumerate(r["states"]):
                writer.writerow([r["plan_id"], k, repr(th), repr(x), repr(y)])
    from_csv = calibrate_recorded(config, export, path)
    for key, cal in base.items():
        assert np.array_equal(cal.scores, with_times[key].scores)
        assert np.array_equal(cal.scores, from_csv[key].scores)


def test_wrapped_angles_and_resampled_times_are_put_back_on_the_grid(setup):
    plans, records = setup.plans, setup.records
    plan = next(p for p in plans.plans.values() if p.controls is not None)
    states = np.array(next(r["states"] for r in records if r["plan_id"] == plan.plan_id))
    wrapped = states.copy()
    wrapped[:, 2] = np.angle(np.exp(1j * states[:, 2]))  # as a robot reports a heading
    fine = np.arange(0, len(states) - 1 + 1e-9, 0.5) * 0.1  # twice the grid's rate
    resampled = np.stack([np.interp(fine, np.arange(len(states)) * 0.1, c)
                          for c in wrapped.T], axis=1)
    resampled[:, 2] = np.angle(np.exp(1j * resampled[:, 2]))
    single = PlanSet({plan.plan_id: plan}, plans.sha256, 1)
    model = Model(0.1, ("x", "y", "theta"), (2,))
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as folder:
        path = _jsonl(Path(folder) / "e.jsonl", [
            {"plan_id": plan.plan_id, "states": wrapped.tolist()},
            {"plan_id": plan.plan_id, "states": resampled.tolist(), "times": fine.tolist()}])
        runs = read_executions(path, single, model)[plan.plan_id]
    assert len(runs) == 2 and not any(r.aborted for r in runs)
    assert np.allclose(runs[0].states, states, atol=1e-9)
    # linear interpolation of the unwrapped heading between grid points: within a turn's
    # curvature (|u| <= 1, dt = 0.1) of the true one; positions likewise
    assert np.allclose(runs[1].states, states, atol=1e-2)


def _bad(tmp_path, setup, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def _lines(records):
    return "".join(json.dumps(r) + "\n" for r in records)


def _cases(records, plans):
    """(name, file name, file text, extra CLI args, what the message names)."""
    good = records
    first = dict(good[0])
    states = first["states"]
    unsolved = [p for p in plans.plans.values() if p.controls is None]
    far = [[s[0] + 1.0, s[1], s[2]] for s in states]
    gap_csv = "plan_id,step,x,y,theta\n" + "".join(
        f"{first['plan_id']},{k},{s[0]},{s[1]},{s[2]}\n" for k, s in enumerate(states) if k != 3)
    cases = [
        ("unknown id", "e.jsonl", _lines([{**first, "plan_id": "p999-0"}, *good[1:]]), (),
         "unknown plan_id"),
        ("id not a string", "e.jsonl", _lines([{**first, "plan_id": 7}, *good[1:]]), (),
         "plan_id must be a string"),
        ("wrong dimension", "e.jsonl",
         _lines([{**first, "states": [s[:2] for s in states]}, *good[1:]]), (), "2 coordinates"),
        ("NaN", "e.jsonl", _lines(good).replace(str(states[4][0]), "NaN", 1), (), "NaN"),
        ("infinity", "e.jsonl", _lines(good).replace(str(states[4][1]), "Infinity", 1), (),
         "NaN or infinite"),
        ("start far from x_init", "e.jsonl", _lines([{**first, "states": far}, *good[1:]]),
         (), "start tolerance"),
        ("longer than the plan", "e.jsonl",
         _lines([{**first, "states": [*states, states[-1]]}, *good[1:]]), (), "states, the plan"),
        ("a planned plan without execution", "e.jsonl", _lines(good[1:]), (),
         "have no execution"),
        ("times not increasing", "e.jsonl",
         _lines([{**first, "times": [0.0] * len(states)}, *good[1:]]), (), "times must increase"),
        ("times of another length", "e.jsonl",
         _lines([{**first, "times": [0.0, 0.1]}, *good[1:]]), (), "times for"),
        ("record starts after the plan", "e.jsonl",
         _lines([{**first, "times": (0.5 + 0.1 * np.arange(len(states))).tolist()}, *good[1:]]),
         (), "not covered"),
        ("not JSON", "e.jsonl", "{oops\n" + _lines(good), (), "not JSON"),
        ("unknown key", "e.jsonl", _lines([{**first, "speed": 1}, *good[1:]]), (),
         "unknown keys"),
        ("CSV header", "e.csv", "plan_id,step,x,y,z\n", (), "state columns"),
        ("CSV step gap", "e.csv", gap_csv, ("--missing", "infinite"), "without a gap"),
        ("CSV not a number", "e.csv", f"plan_id,step,x,y,theta\n{first['plan_id']},0,a,1,2\n",
         ("--missing", "infinite"), "not a number"),
        ("CSV field missing", "e.csv", f"plan_id,step,x,y,theta\n{first['plan_id']},0,1,2\n",
         ("--missing", "infinite"), "missing"),
        ("CSV extra field", "e.csv",
         f"plan_id,step,x,y,theta\n{first['plan_id']},0,1,2,3\n{first['plan_id']},1,1,2,3,4\n",
         ("--missing", "infinite"), "fields"),
        ("extension", "e.txt", _lines(good), (), ".jsonl or .csv"),
        ("empty", "e.jsonl", "", ("--missing", "infinite"), "no executions"),
        ("bad --missing", "e.jsonl", _lines(good), ("--missing", "zero"), "--missing"),
    ]
    if unsolved:  # an execution filed under a problem the planner did not solve
        cases.append(("unsolved plan", "e.jsonl",
                      _lines([*good, {"plan_id": unsolved[0].plan_id, "states": states}]), (),
                      "has no controls"))
    return cases


def test_at_least_fifteen_kinds_of_bad_executions_file(setup, tmp_path):
    config_path, export, records = setup.config_path, setup.export, setup.records
    cases = _cases(records, setup.plans)
    assert len(cases) >= 15
    for name, file_name, text, extra, expected in cases:
        path = tmp_path / file_name
        path.write_text(text)
        out = tmp_path / "cal.json"
        result = _run("calibrate", config_path, "--plans", export, "--executions", path,
                      "--out", out, "--quiet", *extra)
        assert result.exit_code == 2, (name, result.output)
        message = result.stderr.strip()
        assert len(message.splitlines()) == 1 and "Traceback" not in message, (name, message)
        assert expected in message, (name, message)
        assert not out.exists(), name


def test_an_aborted_run_and_a_missing_one_score_infinity_and_are_kept(setup, tmp_path):
    config_path, config, export, plans, records = (
        setup.config_path, setup.config, setup.export, setup.plans, setup.records)
    base = calibrate_recorded(config, export, _jsonl(tmp_path / "a.jsonl", records))
    first = records[0]
    aborted = [{**first, "states": first["states"][:20]}, *records[1:]]
    timed_abort = [{**first, "states": first["states"][:20],
                    "times": (0.1 * np.arange(20)).tolist()}, *records[1:]]
    index = plans.plans[first["plan_id"]].problem_index
    for variant in (aborted, timed_abort):
        cal = calibrate_recorded(config, export, _jsonl(tmp_path / "b.jsonl", variant))
        full = cal[("recorded", "full-state")]
        assert full.n == base[("recorded", "full-state")].n  # kept, not dropped
        position = list(full.problem_indices).index(index)
        assert math.isinf(full.scores[position])
    out = tmp_path / "cal.json"
    result = _run("calibrate", config_path, "--plans", export, "--executions",
                  _jsonl(tmp_path / "c.jsonl", records[1:]), "--missing", "infinite",
                  "--out", out, "--quiet")
    assert result.exit_code == 0, result.output
    cal = next(c for c in load_calibrations(out) if c.score_name == "full-state")
    assert math.isinf(cal.scores[list(cal.problem_indices).index(index)])


def test_plans_edited_or_of_another_config_are_refused(setup, tmp_path):
    config_path, export, records = setup.config_path, setup.export, setup.records
    path = _jsonl(tmp_path / "e.jsonl", records)
    other = dict(CONFIG, seed=4)
    other_path = tmp_path / "other.yaml"
    other_path.write_text(yaml.safe_dump(other))
    result = _run("calibrate", other_path, "--plans", export, "--executions", path,
                  "--out", tmp_path / "cal.json")
    assert result.exit_code == 2 and "seed" in result.stderr
    edited = tmp_path / "edited"
    edited.mkdir()
    (edited / "manifest.json").write_text((export / "manifest.json").read_text())
    (edited / "plans.jsonl").write_text((export / "plans.jsonl").read_text() + "\n")
    (edited / "plans.npz").write_bytes((export / "plans.npz").read_bytes())
    result = _run("calibrate", config_path, "--plans", edited, "--executions", path,
                  "--out", tmp_path / "cal.json")
    assert result.exit_code == 2 and "sha256" in result.stderr
    matched = dict(CONFIG, calibration={**CONFIG["calibration"], "method": "deployment-matched"})
    matched_path = tmp_path / "matched.yaml"
    matched_path.write_text(yaml.safe_dump(matched))
    result = _run("export-plans", matched_path, "--out", tmp_path / "m")
    assert result.exit_code == 2 and "deployment-matched is not supported" in result.stderr
    assert not (tmp_path / "m").exists()
    result = _run("calibrate", matched_path, "--plans", export, "--executions", path,
                  "--out", tmp_path / "cal.json")
    assert result.exit_code == 2 and "deployment-matched is not supported" in result.stderr


def test_export_refuses_a_folder_of_user_files_and_replaces_its_own(setup, tmp_path):
    config_path = setup.config_path
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "notes.txt").write_text("keep me")
    result = _run("export-plans", config_path, "--out", folder, "--quiet")
    assert result.exit_code == 2 and "not a plan export" in result.stderr
    assert (folder / "notes.txt").read_text() == "keep me"
    assert sorted(p.name for p in folder.iterdir()) == ["notes.txt"]
    small = dict(CONFIG, calibration={**CONFIG["calibration"], "n_problems": 2})
    small_path = tmp_path / "small.yaml"
    small_path.write_text(yaml.safe_dump(small))
    for _ in range(2):  # the second run replaces the first export
        result = _run("export-plans", small_path, "--out", tmp_path / "exp", "--quiet",
                      "--workers", 1)
        assert result.exit_code == 0, result.output


def test_an_execution_of_an_unsolved_plan_is_an_error(tmp_path):
    unsolved = Plan("p0-0", 0, 0, np.zeros(3), None)
    solved = Plan("p1-0", 1, 0, np.zeros(3), np.zeros((2, 1)))
    plans = PlanSet({p.plan_id: p for p in (unsolved, solved)}, "0" * 64, 2)
    path = _jsonl(tmp_path / "e.jsonl", [{"plan_id": "p0-0", "states": [[0, 0, 0]] * 3}])
    with pytest.raises(ExecutionsError, match="has no controls"):
        read_executions(path, plans, Model(0.1, ("x", "y", "theta"), (2,)))


@pytest.mark.parametrize("command", ["export-plans", "certify"])
def test_the_new_commands_help_renders_cleanly(command):
    result = CliRunner().invoke(app, [command, "--help"], env={"COLUMNS": "500"},
                                prog_name="cct-drake")
    assert result.exit_code == 0, result.output
    assert "{" not in result.stdout and "``" not in result.stdout
    assert f"Usage: cct-drake {command} [OPTIONS] CONFIG" in result.stdout


def test_auto_from_the_record_is_auto_from_calibrate(setup, tmp_path):
    config = setup.config.updated({"calibration": {"score": [
        {"name": "auto", "choose_by": "room", "judge_problems": 10}]}})
    path = _jsonl(tmp_path / "e.jsonl", setup.records)
    recorded = calibrate_recorded(config, setup.export, path)[("recorded", "auto")]
    simulated = calibrate_scores(config, workers=1, progress=False)[("beta=0.1", "auto")]
    for alpha in config.evaluation.alphas:
        assert recorded.q(alpha) == simulated.q(alpha)
        assert recorded.chosen(alpha) == simulated.chosen(alpha)


def test_the_stand_in_robots_motion_capture_record_lands_on_the_grid(setup):
    """25 Hz samples with a wrapped heading (experiments/robot_standin.py) resample onto the
    10 Hz grid within the interpolation error of the robot's own grid states: a grid time
    between two samples that straddle a change of command (|du| <= 2 rad/s) is off the kinked
    heading by up to 2 rad/s x 0.02 s / 2 = 0.02 rad, the positions by far less."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "experiments" / "robot_standin.py"
    spec = importlib.util.spec_from_file_location("robot_standin", path)
    robot = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(robot)
    plans = [p for p in setup.plans.plans.values() if p.controls is not None][:6]
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        records = [{"plan_id": p.plan_id, **robot.recorded(p.controls, p.x_init, 0.1,
                                                          robot.plan_rng(0, p.plan_id))}
                   for p in plans]
        subset = PlanSet({p.plan_id: p for p in plans}, setup.plans.sha256, 1)
        runs = read_executions(_jsonl(Path(folder) / "e.jsonl", records), subset,
                               Model(0.1, ("x", "y", "theta"), (2,)))
    for plan in plans:
        (run,) = runs[plan.plan_id]
        grid = robot.execute(plan.controls, plan.x_init, 0.1, robot.plan_rng(0, plan.plan_id))
        assert not run.aborted and run.states.shape == grid.shape
        error = np.abs(run.states - grid).max(axis=0)
        assert error[0] < 2e-3 and error[1] < 2e-3 and error[2] < 0.02, error


def test_nominal_states_that_are_not_the_rollout_are_refused(setup, tmp_path):
    lines = [json.loads(t) for t in (setup.export / "plans.jsonl").read_text().splitlines()]
    solved = next(line for line in lines if line["controls"] is not None)
    solved["nominal_states"][-1][0] += 0.5
    write_export(tmp_path / "export", setup.config, lines)  # a consistent hash, edited states
    with pytest.raises(ValueError, match="not its controls' rollout"):
        read_export(tmp_path / "export", setup.config)


def test_record_options_go_together_and_refuse_a_store(setup, tmp_path):
    path = _jsonl(tmp_path / "e.jsonl", setup.records)
    store = tmp_path / "store.sqlite"
    for args, message in [(("--plans", setup.export), "go together"),
                          (("--executions", path), "go together"),
                          (("--plans", setup.export, "--executions", path, "--store", store),
                           "--store is not used")]:
        result = _run("calibrate", setup.config_path, *args, "--out", tmp_path / "cal.json")
        assert result.exit_code == 2 and message in result.stderr, result.output
    assert not store.exists() and not (tmp_path / "cal.json").exists()


def test_a_closed_loop_export_carries_the_gains_a_robot_tracks_with(tmp_path):
    """Under ``execution: lqr`` each exported plan carries its gains, bounds and angle indices;
    a robot that applies u = clip(ū + K (x − x̂), bounds) with them, written here from the JSON
    alone, gives through the file the calibration ``calibrate`` makes under the same law."""
    data = {**CONFIG, "execution": {"controller": "lqr"},
            "system": {**CONFIG["system"], "true_systems": [], "noise_draws_per_plan": 1},
            "calibration": {**CONFIG["calibration"], "score": ["full-state", "position"]}}
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(data))
    config = load_config(path)
    export = tmp_path / "export"
    write_export(export, config, export_plans(config, workers=1, progress=False))
    lines = [json.loads(t) for t in (export / "plans.jsonl").read_text().splitlines()]
    solved = [line for line in lines if line["controls"] is not None]
    assert solved and all(line["execution"]["controller"] == "lqr" for line in solved)
    from cct_drake.workflows.systems import system_by_id, true_systems

    true = system_by_id(true_systems(config.system), "beta=0.1").dynamics  # deterministic
    records = []
    for line in solved:
        gains, ubar = np.asarray(line["gains"]), np.asarray(line["controls"])
        xhat, lo, hi = (np.asarray(line[k]) for k in ("nominal_states", "control_lower",
                                                        "control_upper"))
        x = [np.asarray(line["x_init"], dtype=float)]
        for t in range(len(ubar)):
            error = x[-1] - xhat[t]
            for i in line["angle_indices"]:
                error[i] = (error[i] + np.pi) % (2 * np.pi) - np.pi
            u = np.clip(ubar[t] + gains[t] @ error, lo, hi)
            x.append(true.step(x[-1][None], u[None])[0])
        records.append({"plan_id": line["plan_id"], "states": np.asarray(x).tolist()})
    executions = _jsonl(tmp_path / "executions.jsonl", records)
    recorded = calibrate_recorded(config, export, executions)
    simulated = calibrate_scores(config, workers=1, progress=False)
    for score in ("full-state", "position"):
        rec = next(c for key, c in recorded.items() if key[1] == score)
        sim = simulated["beta=0.1", score]
        np.testing.assert_allclose(rec.scores, sim.scores, rtol=1e-9, atol=1e-12)
        assert rec.identity["execution"] == sim.identity["execution"]
