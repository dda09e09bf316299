"""Certifying a plan made by anything (``cct-drake certify``), and the tube radii any tool can
check a certificate with.

A plan is its problem and its controls; the controls are re-rolled through the config's
nominal model and the calibration's tube at level ``α`` is checked against the original
problem by :meth:`~cct_drake.conformal.calibration.BoundCalibration.certify` (the shared
certificate), never against states the plan brings along. The paper's ``sup-over-plans``
guarantee holds for any control sequence that solves the tightened problem, so any planner's
plan can be certified; a deployment-matched calibration certifies only its own planner's plans
and is refused here.

``tube_radii`` gives, for every score of the calibration file (on the same true system), the
tube's position radius ``r_t`` at every step ``t = 0..T`` of the nominal trajectory (None
where the radius is infinite); a capsule score's tube is the set of points within ``r_t`` of
the segment ``tube_segments[t]`` (both ends the nominal position for a ball). A plan is
certified exactly when every such disc (or capsule) lies in the workspace and off every
obstacle, and the terminal one inside the goal disc.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cct_drake.conformal import Certificate, certify, load_calibrations, max_certified_level
from cct_drake.problems import PlanningProblem
from cct_drake.workflows import build


class PlanError(ValueError):
    """A plan file that is not one; one line naming what is wrong."""


def read_plan(path: Path, config) -> tuple[PlanningProblem, np.ndarray]:
    """The problem and controls of a plan file: one JSON object (a ``plans.jsonl`` line, or
    ``{"problem", "x_init", "controls"}``)."""
    try:
        text = Path(path).read_text()
    except OSError as err:
        raise PlanError(f"--plan {path}: cannot read ({err.strerror.lower()})") from None
    lines = [line for line in text.splitlines() if line.strip()]
    try:
        data = json.loads(text if len(lines) != 1 else lines[0])
    except json.JSONDecodeError:
        raise PlanError(f"--plan {path}: not one JSON object ({len(lines)} lines; give one "
                        "plan)") from None
    if not isinstance(data, dict) or "problem" not in data or "controls" not in data:
        raise PlanError(f'--plan {path}: expected {{"problem", "x_init", "controls"}}')
    nominal = build.nominal_model(config.system)
    problem = _problem(data, nominal, path)
    controls = data["controls"]
    if controls is None:
        raise PlanError(f"--plan {path}: controls is null (the planner found no plan)")
    try:
        controls = np.asarray(controls, dtype=float)
    except (TypeError, ValueError):
        raise PlanError(f"--plan {path}: controls must be a T x m list of numbers") from None
    if controls.ndim != 2 or controls.shape[1] != nominal.control_dim or not len(controls):
        raise PlanError(f"--plan {path}: controls must be T x {nominal.control_dim}, got shape "
                        f"{controls.shape}")
    if not np.all(np.isfinite(controls)):
        raise PlanError(f"--plan {path}: a control is NaN or infinite")
    return problem, controls


def _problem(data: dict, nominal, path) -> PlanningProblem:
    spec = data["problem"]
    if not isinstance(spec, dict):
        raise PlanError(f"--plan {path}: problem must be a JSON object (as solve --json gives)")
    x_init = data.get("x_init", spec.get("x_init"))
    if "x_init" in spec and "x_init" in data and spec["x_init"] != data["x_init"]:
        raise PlanError(f"--plan {path}: x_init differs from problem.x_init")
    try:
        problem = PlanningProblem.from_dict({**spec, "x_init": x_init},
                                            nominal.position_indices)
    except (KeyError, TypeError, ValueError, IndexError) as err:
        raise PlanError(f"--plan {path}: not a problem ({type(err).__name__}: {err})") from None
    if problem.x_init.shape != (nominal.state_dim,):
        raise PlanError(f"--plan {path}: x_init has {problem.x_init.size} coordinates, the "
                        f"{nominal.name} model has {nominal.state_dim}")
    return problem


def tube_radii(calibrations: dict, controls, problem: PlanningProblem, nominal, alpha: float
               ) -> tuple[dict, dict]:
    """Per score, the position radius at every step of the re-rolled nominal trajectory and
    the tube's segment ends (None for a level the calibration has no tube at)."""
    radii, segments = {}, {}
    for name, cal in calibrations.items():
        try:
            tube = cal.tube(alpha, problem.horizon + 1)
        except ValueError:  # a calibration per level, at another level
            radii[name] = segments[name] = None
            continue
        cert = certify(controls, problem, nominal, tube)
        radii[name] = [r if math.isfinite(r) else None for r in cert.radii.tolist()]
        segments[name] = cert.segments.tolist()
    return radii, segments


def same_system(path, calibration) -> dict:
    """Every calibration of the file at ``path`` made on ``calibration``'s true system, by
    score name (as the config names it)."""
    return {c.identity.get("score", {}).get("name", c.score_name): c
            for c in load_calibrations(path)
            if c.identity.get("true_system") == calibration.identity.get("true_system")}


@dataclass(frozen=True, eq=False)
class CertifyReport:
    """What ``cct-drake certify`` reports about one plan."""

    problem: PlanningProblem
    alpha: float
    q: float
    score: str
    certificate: Certificate
    max_certified_level: float | None
    tube_radii: dict
    tube_segments: dict
    controls: np.ndarray

    def to_dict(self) -> dict:
        cert = self.certificate
        violation = None
        if not cert.certified:
            clearance = cert.failed_clearance
            violation = {"step": cert.failed_step, "set": cert.failed_set,
                         "clearance": None if math.isnan(clearance) else clearance}
        return {"problem": self.problem.to_dict(), "alpha": self.alpha,
                "q": self.q if math.isfinite(self.q) else None, "score": self.score,
                "certified": cert.certified, "certificate_reason": cert.reason,
                "violation": violation, "max_certified_level": self.max_certified_level,
                "controls": self.controls.tolist(),
                "nominal_states": cert.nominal_states.tolist(),
                "tube_radii": self.tube_radii, "tube_segments": self.tube_segments}

    def summary(self) -> str:
        cert, level = self.certificate, self.max_certified_level
        verdict = "certified" if cert.certified else (
            f"not certified: {cert.reason} (set {cert.failed_set}, step {cert.failed_step}, "
            f"clearance {cert.failed_clearance:.4g})")
        return "\n".join([f"alpha={self.alpha:g}: {verdict}",
                          "highest certified level 1-alpha: "
                          + ("none" if level is None else f"{level:.3g}")])


def certify_plan(config, calibration_path: Path, problem: PlanningProblem, controls,
                 alpha: float, beta: float | None = None, score: str | None = None
                 ) -> CertifyReport:
    """Certify ``controls`` on ``problem`` with the calibration of the file chosen as ``solve``
    chooses it (any planner's plan: the planner is not compared)."""
    from cct_drake.workflows.solve import calibration_for_solve

    try:
        cal, _ = calibration_for_solve(calibration_path, config, None, beta, score)
    except OSError as err:
        raise PlanError(f"--calibration {calibration_path}: cannot read "
                        f"({err.strerror.lower()})") from None
    nominal = build.nominal_model(config.system)
    cert = cal.certify(controls, problem, nominal, alpha)
    level = max_certified_level(cal, controls, problem, nominal)
    radii, segments = tube_radii(same_system(calibration_path, cal), controls, problem,
                                 nominal, alpha)
    return CertifyReport(problem, alpha, cal.q(alpha), cal.score_name, cert, level, radii,
                         segments, controls)
