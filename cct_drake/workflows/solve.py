"""One problem through the whole pipeline: tighten, plan, certify, execute, judge."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cct_drake.config import ExperimentConfig
from cct_drake.conformal import Calibration, CalibrationDiagnostics, diagnose, max_certified_level
from cct_drake.planners import PlanResult
from cct_drake.problems import PlanningProblem
from cct_drake.workflows import build
from cct_drake.workflows import recorded_system as recorded
from cct_drake.workflows.batch.seeds import task_rng
from cct_drake.workflows.calibration import METHODS, calibration_identity, planner_form
from cct_drake.workflows.evaluate import PlanEvaluation, plan_at_level
from cct_drake.workflows.systems import (
    PYTHON,
    TrueSystem,
    beta_unknown,
    select_by_beta,
    system_by_id,
    true_systems,
)
from cct_drake.workflows.systems import from_identity as plugin_from_identity


@dataclass(frozen=True, eq=False)
class SolveReport:
    """Everything ``cct-drake solve`` reports about one problem."""

    problem: PlanningProblem
    system: TrueSystem
    nominal_name: str
    dt: float
    alpha: float
    q: float
    plan: PlanResult
    evaluation: PlanEvaluation | None
    max_certified_level: float | None = None
    """Highest ``1 - α`` at which the plan is certified (None: at none, or no plan)."""
    diagnostics: CalibrationDiagnostics | None = None
    tube_radii: dict | None = None
    """Per score, the tube's position radius at every step (:mod:`plan_certificate`)."""
    execution: dict | None = None
    """The tracking law the plan was executed under (its identity; None: open loop)."""

    def to_dict(self) -> dict:
        """The JSON document of ``cct-drake solve --json``."""
        ev = self.evaluation
        cert = ev.certificate if ev else None
        return {
            "problem": self.problem.to_dict(),
            "system": self.nominal_name,
            "dt": self.dt,
            "beta": self.system.beta,
            "alpha": self.alpha,
            "q": None if math.isinf(self.q) else self.q,
            "planner": self.plan.planner,
            "status": self.plan.status.value,
            "found": self.plan.found,
            "certified": bool(cert and cert.certified),
            "certificate_reason": cert.reason if cert else None,
            "max_certified_level": self.max_certified_level,
            "controls": None if self.plan.controls is None else self.plan.controls.tolist(),
            "nominal_states": None if cert is None else cert.nominal_states.tolist(),
            "true_states": None if ev is None or ev.true_states is None
            else ev.true_states.tolist(),
            **_judgement(ev, self.system),
            "planning_time_s": self.plan.planning_time_s,
            "iterations": self.plan.iterations,
            "planner_info": {k: v for k, v in self.plan.info.items() if _jsonable(v)},
            "tube_radii": self.tube_radii,
            "execution": self.execution or {"controller": "open-loop"},
        }

    def summary(self) -> str:
        """A short human-readable report."""
        lines = [
            f"problem {self.problem!r}",
            *([f"calibration: {self.diagnostics}"] if self.diagnostics else []),
            f"system {self.nominal_name} ({self.system.label}), alpha={self.alpha:g}, "
            f"q={self.q:.4g}, planner {self.plan.planner}",
            f"plan: {self.plan.status.value} in {self.plan.planning_time_s * 1e3:.1f} ms, "
            f"{self.plan.iterations} iterations, {self.plan.n_steps} steps",
        ]
        if self.evaluation is not None:
            ev = self.evaluation
            lines.append(f"certificate: {ev.certificate!r}")
            level = self.max_certified_level
            lines.append("highest certified level 1-alpha: "
                         + ("none" if level is None else f"{level:.3g}"))
            lines.append("true system: not executed (a recorded calibration)"
                         if ev.true_states is None else
                         f"true system: covered={ev.covered}, task_completed={ev.task_completed}")
            if self.execution is not None:
                lines.append(f"executed under {self.execution['controller']} feedback")
        elif self.plan.info.get("reason"):
            lines.append(f"reason: {self.plan.info['reason']}")
        return "\n".join(lines)


def _judgement(ev: PlanEvaluation | None, system: TrueSystem) -> dict:
    """``covered`` and ``task_completed``: null on a recorded system, which executes nothing."""
    if system.label == recorded.RECORDED:
        return {"covered": None, "task_completed": None}
    return {"covered": bool(ev and ev.covered), "task_completed": bool(ev and ev.task_completed)}


def _jsonable(v) -> bool:
    return isinstance(v, str | int | float | bool) or v is None


def calibration_for_solve(path, config: ExperimentConfig, planner_config, beta: float | None,
                          score_name: str | None = None, label: str | None = None):
    """The calibration of a file that ``solve`` certifies with, and the true system it was made
    on, checked against what ``solve`` is about to do.

    The file may hold several true systems and scores: ``beta`` or ``label`` (the system's
    label, ``--true-system``) chooses among the systems (it is only a check when there is
    one), ``score_name`` (default: the config's first score)
    among the scores. The calibration's identity must agree with the config (nominal model,
    problem distribution, score, method) and name ``planner_config`` among its planners
    (None: any planner's plan, as ``certify`` takes it).

    Raises
    ------
    ValueError
        One line naming what does not match (:class:`CalibrationMismatch` for the identity).
    """
    from cct_drake.conformal import CalibrationMismatch, load_calibrations

    score_name = score_name or config.calibration.score[0].name
    entries = load_calibrations(path)
    def named(c):  # the score as configured (auto's entry holds the score it chose)
        return c.identity.get("score", {}).get("name", c.score_name)

    scored = [c for c in entries if named(c) == score_name]
    if not scored:
        have = sorted({named(c) for c in entries})
        raise CalibrationMismatch(f"calibration mismatch: score: the file holds {have}, "
                                  f"the config's score is {score_name!r}")
    chosen = _chosen_system(scored, beta, label)
    if len(chosen) > 1:
        labels = ", ".join(c.label for c in chosen)
        raise ValueError(f"the file holds several true systems ({labels}); choose one with "
                         "--true-system LABEL (or --beta)")
    cal = chosen[0]
    if "true_system" not in cal.identity:
        raise CalibrationMismatch("calibration mismatch: the file records no true system")
    system = _true_system_of(cal, config)
    spec = next((s for s in config.calibration.score if s.name == score_name), None)
    if spec is None:
        raise CalibrationMismatch(f"calibration mismatch: score: the config has no "
                                  f"{score_name!r} score")
    nominal = build.nominal_model(config.system)
    expected = calibration_identity(config, METHODS[config.calibration.method], system, spec,
                                    [config.planner], nominal)
    del expected["planner"]  # one of the recorded planners, not the list: check_planner
    cal.check(expected)
    if planner_config is not None:  # strict for every method: the CLI deploys this planner
        cal.check_planner(planner_form(planner_config))
    return cal, system


def _chosen_system(entries: list[Calibration], beta: float | None, label: str | None) -> list:
    """The calibrations of ``entries`` made on the true system of ``beta`` or ``label``."""
    from cct_drake.conformal import CalibrationMismatch

    if label is not None:
        chosen = [c for c in entries if c.label == label]
        if not chosen:
            raise CalibrationMismatch(f"calibration mismatch: --true-system {label}: the file "
                                      f"holds {', '.join(c.label for c in entries)}")
        return chosen
    if beta is None:
        return entries
    chosen = [c for c in entries if c.identity.get("true_system", {}).get("beta") is not None
              and np.isclose(c.identity["true_system"]["beta"], beta)]
    if not chosen:
        systems = [(c.label, c.identity.get("true_system", {}).get("beta")) for c in entries]
        reason = beta_unknown(beta, systems, "the file's")
        raise CalibrationMismatch(f"calibration mismatch: true_system.beta: {reason}")
    return chosen


def select_system(config: ExperimentConfig, beta: float | None,
                  label: str | None = None) -> TrueSystem:
    """The config's true system with the given ``label`` (``--true-system``) or ``beta``
    (``--beta``; the first one when both are None)."""
    systems = true_systems(config.system)
    return select_by_beta(systems, beta) if label is None else system_by_id(systems, label)


def _true_system_of(cal, config: ExperimentConfig) -> TrueSystem:
    """The true system a calibration's identity names: one of the package's, a simulator
    plugged in by import path (:func:`~cct_drake.workflows.systems.plugin_true_systems`), or
    the robot of a recorded calibration (:mod:`cct_drake.workflows.recorded_system`), which
    cannot execute."""
    identity = cal.identity["true_system"]
    if recorded.is_recorded(identity):
        return recorded.from_identity(identity)
    draws = cal.identity.get("method", {}).get("noise_draws_per_plan", 1)
    if identity.get("name") == PYTHON:
        return plugin_from_identity(cal.label, identity, build.nominal_model(config.system),
                                    draws)
    return TrueSystem(cal.label, build.dynamics_from_identity(identity), draws)


def solve_problem(
    config: ExperimentConfig,
    index: int,
    alpha: float,
    calibration: Calibration,
    system: TrueSystem,
    planner=None,
) -> SolveReport:
    """Test problem ``index`` of ``config`` through the pipeline at level ``alpha``.

    The problem is the experiment's test problem ``index``; the planner's and the execution's
    seeds are the solve's own (``alpha`` need not be one of the config's levels, but for a
    calibration that exists per level only: deployment-matched or ``auto``), so the plan may
    differ from the experiment's row for the same problem.
    """
    nominal = build.nominal_model(config.system)
    planner = planner or build.make_planner(config.planner, nominal)
    problem = build.sample_problem(config, "test", index)
    law = build.tracking_law(config, nominal)
    executes = system.label != recorded.RECORDED  # a record cannot execute a new plan
    outcome = plan_at_level(planner, problem, nominal, system.dynamics if executes else None,
                            calibration, alpha,
                            task_rng(config.seed, "test", index, "plan"),
                            task_rng(config.seed, "test", index, "execute"),
                            config.evaluation.task_within_state_bounds, law)
    plan = outcome.plan
    level = None
    if plan.found:
        level = max_certified_level(calibration, plan.controls, problem, nominal)
        if calibration.plans_of_its_planner and outcome.evaluation.certificate.certified:
            level = round(1 - alpha, 10)  # deployment-matched: this plan's level only
    return SolveReport(problem, system, nominal.name, nominal.dt, alpha, outcome.q, plan,
                       outcome.evaluation, level, diagnose(calibration, alpha),
                       execution=law.identity() if law.closed_loop else None)
