"""Calibrating from recorded executions: the robot as the true system.

The computation is :mod:`cct_drake.workflows.calibration`'s with the simulated executions
replaced by the recorded ones: each calibration problem's envelope is the step-wise maximum of
every score's deviations over every execution of every one of its plans
(:func:`~cct_drake.workflows.calibration.problem_scores.add_execution`), the nominal trajectory
the export's rollout of the plan's controls (checked against a re-roll when the export is read,
:func:`~cct_drake.workflows.plan_export.read_export`); the calibrations are then made
by :func:`~cct_drake.workflows.calibration.sup_over_plans.sup_over_plans`, for the paper's
quantile, the PAC one (``pac_delta``) and ``auto`` alike. A problem with an aborted execution scores
``+inf``. When the record is what the package's own true system does, the result is the one of
``calibrate`` with that system, bit for bit (tested).

The guarantee is the paper's, with the robot as the true system: it needs the calibration
problems, the executions and the deployed plans' executions to be alike (the same robot, the
same conditions), and every execution kept, failures included.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cct_drake.config import ExperimentConfig
from cct_drake.workflows import build
from cct_drake.workflows.calibration.problem_scores import (
    ProblemScores,
    add_execution,
    envelope_measures,
)
from cct_drake.workflows.calibration.sup_over_plans import sup_over_plans
from cct_drake.workflows.plan_export import PlanSet, read_export
from cct_drake.workflows.recorded import START_TOLERANCE, Execution, Model, read_executions
from cct_drake.workflows.recorded_system import RECORDED, recorded_system


def reader_model(config: ExperimentConfig) -> Model:
    """What the executions reader needs of the config's nominal model."""
    nominal = build.nominal_model(config.system)
    return Model(nominal.dt, tuple(nominal.state_names), tuple(nominal.angle_indices))


def recorded_scores(config: ExperimentConfig, plans: PlanSet,
                    executions: dict[str, list[Execution]]) -> list[ProblemScores]:
    """Every calibration problem's envelopes on the recorded true system, in index order."""
    nominal = build.nominal_model(config.system)
    measures = envelope_measures(config, nominal)
    horizon = config.problems.horizon
    by_problem: dict[int, list] = {i: [] for i in range(plans.n_problems)}
    for plan in plans.plans.values():
        if plan.controls is not None:
            by_problem[plan.problem_index].append(plan)
    results = []
    for index, problem_plans in by_problem.items():
        env = {name: m.empty_envelope(horizon + 1) for name, m in measures.items()}
        aborted = False
        for plan in problem_plans:
            nominal_states = plan.nominal_states  # the export's rollout, checked on reading
            for run in executions[plan.plan_id]:
                aborted |= run.aborted
                if len(run.states):
                    add_execution(env, measures, nominal_states[: len(run.states)], run.states)
        results.append(ProblemScores(index, len(problem_plans), {RECORDED: env}, aborted))
    return results


def calibrate_recorded(config: ExperimentConfig, plans_dir: Path, executions_path: Path,
                       missing: str = "error", start_tolerance: float = START_TOLERANCE,
                       workers=None, progress=True, executor=None) -> dict:
    """One calibration per score of ``config`` from an export and its executions, keyed by
    ``("recorded", score name)``; their identity's ``true_system`` is ``{name: recorded,
    plans_sha256, executions_sha256}``.

    ``workers``, ``progress`` and ``executor`` serve ``auto``'s selection problems (planned on
    the nominal model; nothing is executed).
    """
    plans = read_export(Path(plans_dir), config)
    executions = read_executions(Path(executions_path), plans, reader_model(config), missing,
                                 start_tolerance)
    system = recorded_system(plans.sha256, build.file_sha256(str(executions_path)))
    results = recorded_scores(config, plans, executions)
    calibrations = {}
    for spec in config.calibration.score:
        cal = sup_over_plans(config, results, RECORDED, spec.name, workers=workers,
                             progress=progress, executor=executor, system=system)
        cal.metadata["executions"] = {"n": sum(len(v) for v in executions.values()),
                                      "aborted_problems": int(sum(r.aborted for r in results))}
        calibrations[(RECORDED, spec.name)] = cal
    return calibrations


def executions_from_system(config: ExperimentConfig, plans: PlanSet, label: str) -> list[dict]:
    """JSON Lines records of the plans executed on the config's own true system ``label``,
    with the random streams ``calibrate`` uses: the record that makes the file route
    reproduce ``calibrate`` (a test, and a template for a simulator's script)."""
    from cct_drake.workflows.batch.seeds import task_rng
    from cct_drake.workflows.systems import system_by_id, true_systems

    systems = true_systems(config.system)
    system = system_by_id(systems, label)
    s = systems.index(system)
    records = []
    for plan in plans.plans.values():
        if plan.controls is None:
            continue
        for d in range(system.draws):
            rng = task_rng(config.seed, "calibration", plan.problem_index, "execute", s,
                           plan.plan_index, d)
            states = system.dynamics.rollout(plan.x_init, plan.controls, rng)
            records.append({"plan_id": plan.plan_id, "states": np.asarray(states).tolist()})
    return records
