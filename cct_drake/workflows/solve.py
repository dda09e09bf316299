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
from cct_drake.workflows.evaluate import PlanEvaluation, plan_at_level
from cct_drake.workflows.seeds import task_rng


@dataclass(frozen=True, eq=False)
class SolveReport:
    """Everything ``cct-drake solve`` reports about one problem."""

    problem: PlanningProblem
    system: build.TrueSystem
    nominal_name: str
    dt: float
    alpha: float
    q: float
    plan: PlanResult
    evaluation: PlanEvaluation | None
    max_certified_level: float | None = None
    """Highest ``1 - α`` at which the plan is certified (None: at none, or no plan)."""
    diagnostics: CalibrationDiagnostics | None = None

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
            "true_states": None if ev is None else ev.true_states.tolist(),
            "covered": bool(ev and ev.covered),
            "task_completed": bool(ev and ev.task_completed),
            "planning_time_s": self.plan.planning_time_s,
            "iterations": self.plan.iterations,
            "planner_info": {k: v for k, v in self.plan.info.items() if _jsonable(v)},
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
            lines.append(f"true system: covered={ev.covered}, task_completed={ev.task_completed}")
        elif self.plan.info.get("reason"):
            lines.append(f"reason: {self.plan.info['reason']}")
        return "\n".join(lines)


def _jsonable(v) -> bool:
    return isinstance(v, str | int | float | bool) or v is None


def select_system(config: ExperimentConfig, beta: float | None) -> build.TrueSystem:
    """The true system with the given ``beta`` (the first one when ``beta`` is None)."""
    systems = build.true_systems(config.system)
    if beta is None:
        return systems[0]
    for system in systems:
        if system.beta is not None and np.isclose(system.beta, beta):
            return system
    known = [s.beta for s in systems]
    raise ValueError(f"--beta {beta} is not one of the config's betas {known}")


def solve_problem(
    config: ExperimentConfig,
    index: int,
    alpha: float,
    calibration: Calibration,
    system: build.TrueSystem,
    planner=None,
) -> SolveReport:
    """Test problem ``index`` of ``config`` through the pipeline at level ``alpha``.

    The problem is the experiment's test problem ``index``; the planner's and the execution's
    seeds are the solve's own (``alpha`` need not be one of the config's levels), so the plan
    may differ from the experiment's row for the same problem.
    """
    nominal = build.nominal_model(config.system)
    planner = planner or build.make_planner(config.planner, nominal)
    problem = build.sample_problem(config, "test", index)
    outcome = plan_at_level(planner, problem, nominal, system.dynamics, calibration, alpha,
                            task_rng(config.seed, "test", index, "plan"),
                            task_rng(config.seed, "test", index, "execute"))
    plan = outcome.plan
    level = None
    if plan.found:
        level = max_certified_level(calibration, plan.controls, problem, nominal)
    return SolveReport(problem, system, nominal.name, nominal.dt, alpha, outcome.q, plan,
                       outcome.evaluation, level, diagnose(calibration, alpha))
