"""Handing the calibration plans to a robot: ``plans.jsonl``, ``manifest.json``, ``plans.npz``.

The plans are those :mod:`cct_drake.workflows.calibration` executes on a simulated true system
(:func:`~cct_drake.workflows.calibration.problem_scores.calibration_plans`: the same problems,
seeds, planner and number of plans per problem), so that executing them on a robot and bringing
the record back (:mod:`cct_drake.workflows.recorded`) is the same calibration with the robot as
the true system.

``plans.jsonl`` holds one JSON object per plan: ``plan_id`` (``"p{problem}-{plan}"``),
``problem_index``, ``plan_index``, ``problem`` (as ``solve --json`` gives it), ``dt``,
``x_init``, ``controls`` (``T × m``), ``nominal_states`` (``(T + 1) × n``), ``state_names``,
``control_names``; under a closed-loop ``execution`` law also ``execution`` (the law),
``gains`` (``T × m × n``), ``control_lower``, ``control_upper`` and ``angle_indices``, so that
the robot tracks the plan as calibration assumes. A problem on which the planner found no plan
is one line with ``plan_index`` 0 and ``controls`` and ``nominal_states`` null: it is left out
of the quantile (or scores ``+inf`` under ``calibration.unplanned: infinite``) and counted, as
in ``calibrate``. ``manifest.json`` holds the resolved config, the identity the calibration
will be bound to, the package version and the SHA-256 of ``plans.jsonl``. ``plans.npz`` holds
the same numbers in binary, so that reading an export back (:func:`read_export`, which checks
both files' hashes and that the config agrees) parses no numbers from text.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np

import cct_drake
from cct_drake.config import ExperimentConfig
from cct_drake.conformal.identity import identity_mismatch
from cct_drake.sections import dump_registered
from cct_drake.workflows import build
from cct_drake.workflows.batch.pool import run_tasks
from cct_drake.workflows.calibration import METHODS, calibration_identity
from cct_drake.workflows.calibration.problem_scores import calibration_plans
from cct_drake.workflows.recorded_system import recorded_system

FORMAT = "cct_drake.plans/1"
PLANS_NAME, MANIFEST_NAME, ARRAYS_NAME = "plans.jsonl", "manifest.json", "plans.npz"
EXPORT_FILES = (PLANS_NAME, MANIFEST_NAME, ARRAYS_NAME)
"""Every file an export writes into its directory (and ``calibrate --plans`` reads)."""


def refuse_matched(config: ExperimentConfig) -> None:
    """The deployment-matched method is not offered from recorded executions: one line that
    says why and what to use."""
    method = METHODS[config.calibration.method]
    if method.not_recorded is not None:
        raise ValueError(f"calibration.method {method.name} is not supported from recorded "
                         f"executions ({method.not_recorded}); use sup-over-plans, with "
                         "pac_delta or the auto score")


def problem_records(config: ExperimentConfig, index: int) -> list[dict]:
    """The ``plans.jsonl`` lines of calibration problem ``index`` (one ``controls: null`` line
    when no plan was found)."""
    nominal = build.nominal_model(config.system)
    planner = build.make_planner(config.planner, nominal)
    problem, plans = calibration_plans(config, index, planner)
    common = {"problem_index": index, "problem": problem.to_dict(), "dt": nominal.dt,
              "x_init": problem.x_init.tolist(), "state_names": list(nominal.state_names),
              "control_names": list(nominal.control_names)}
    if not plans:
        return [{"plan_id": plan_id(index, 0), "plan_index": 0, **common, "controls": None,
                 "nominal_states": None}]
    law = build.tracking_law(config, nominal)
    lines = []
    for k, controls in enumerate(plans):
        tracked = law.track(controls, x_init=problem.x_init)
        line = {"plan_id": plan_id(index, k), "plan_index": k, **common,
                "controls": controls.tolist(), "nominal_states": tracked.nominal_states.tolist()}
        if law.closed_loop:
            line.update(_feedback(law, tracked))
        lines.append(line)
    return lines


def _feedback(law, tracked) -> dict:
    """What a robot needs to execute a plan under a closed-loop law as calibration assumes:
    ``u_t = clip(ū_t + K_t (x_t − x̂_t), control_lower, control_upper)``, the error's
    ``angle_indices`` wrapped to [−π, π) (:mod:`cct_drake.controllers`)."""
    return {"execution": law.identity(), "gains": tracked.gains.tolist(),
            "control_lower": tracked.control_lower.tolist(),
            "control_upper": tracked.control_upper.tolist(),
            "angle_indices": [int(i) for i in tracked.angle_indices]}


def plan_id(problem_index: int, plan_index: int) -> str:
    return f"p{problem_index}-{plan_index}"


def export_plans(config: ExperimentConfig, workers=None, progress=True, executor=None
                 ) -> list[dict]:
    """Every calibration problem's ``plans.jsonl`` lines, in problem order."""
    refuse_matched(config)
    build.make_planner(config.planner, build.nominal_model(config.system))  # compile first
    per_problem = run_tasks(partial(problem_records, config),
                            range(config.calibration.n_problems), workers,
                            desc="planning", progress=progress, executor=executor)
    return [line for lines in per_problem for line in lines]


def export_identity(config: ExperimentConfig, plans_sha256: str) -> dict:
    """The identity a calibration from this export will be bound to, but its score and the
    executions' hash (:func:`~cct_drake.workflows.calibration.calibration_identity`)."""
    nominal = build.nominal_model(config.system)
    identity = calibration_identity(config, METHODS[config.calibration.method],
                                    recorded_system(plans_sha256), config.calibration.score[0],
                                    [config.planner], nominal)
    del identity["score"]
    return identity


def plans_identity(config: ExperimentConfig) -> dict:
    """What the plans depend on: a config that agrees here plans exactly these plans (its
    scores, quantile and levels may differ)."""
    cal = config.calibration
    return {"seed": config.seed,
            "nominal_model": build.nominal_model(config.system).identity(),
            "problems": config.problems.model_dump(mode="json"),
            "planner": dump_registered(config.planner),
            "calibration": {"n_problems": cal.n_problems,
                            "plans_per_problem": cal.plans_per_problem,
                            "max_attempts_per_problem": cal.attempts}}


def check_export_dir(out: Path) -> None:
    """Refuse ``out`` unless it is absent, empty, or an earlier export (which is replaced)."""
    if not out.exists():
        return
    if not out.is_dir():
        raise ValueError(f"--out {out} is a file, not a directory")
    names = {p.name for p in out.iterdir()}
    if not names:
        return
    own = names <= set(EXPORT_FILES) and MANIFEST_NAME in names
    if own:
        try:
            own = json.loads((out / MANIFEST_NAME).read_text()).get("format") == FORMAT
        except (OSError, ValueError, AttributeError):
            own = False
    if not own:
        raise ValueError(f"--out {out} holds files that are not a plan export; name a new or "
                         "empty directory")


def write_export(out: Path, config: ExperimentConfig, lines: list[dict]) -> str:
    """Write ``plans.jsonl``, ``manifest.json`` and ``plans.npz`` (the same plans' numbers in
    binary, which :func:`read_export` reads instead of parsing the text) into ``out``;
    returns the plans' SHA-256.

    Each file is written beside its final name and moved there, so an interrupted export
    leaves no half file under the final name.
    """
    text = "".join(json.dumps(line) + "\n" for line in lines).encode()
    sha = hashlib.sha256(text).hexdigest()
    arrays = _arrays(lines)
    manifest = {"format": FORMAT, "cct_drake_version": cct_drake.__version__,
                "plans_sha256": sha, "arrays_sha256": hashlib.sha256(arrays).hexdigest(),
                "n_plans": sum(ln["controls"] is not None for ln in lines),
                "n_problems": config.calibration.n_problems,
                "problems_without_plans": sum(ln["controls"] is None for ln in lines),
                "identity": export_identity(config, sha),
                "plans_depend_on": plans_identity(config),
                "config": config.model_dump(mode="json")}
    out.mkdir(parents=True, exist_ok=True)
    _write_atomic(out / PLANS_NAME, text)
    _write_atomic(out / ARRAYS_NAME, arrays)
    _write_atomic(out / MANIFEST_NAME, json.dumps(manifest, indent=1).encode())
    return sha


def _arrays(lines: list[dict]) -> bytes:
    """The numbers of ``plans.jsonl`` as one ``.npz``: per plan its id, indices, start and
    number of steps (-1: no plan), and every plan's controls and nominal states stacked."""
    solved = [ln for ln in lines if ln["controls"] is not None]
    buffer = io.BytesIO()
    np.savez(buffer, plan_id=np.array([ln["plan_id"] for ln in lines]),
             problem_index=np.array([ln["problem_index"] for ln in lines], dtype=int),
             plan_index=np.array([ln["plan_index"] for ln in lines], dtype=int),
             x_init=np.array([ln["x_init"] for ln in lines], dtype=float),
             n_steps=np.array([-1 if ln["controls"] is None else len(ln["controls"])
                               for ln in lines], dtype=int),
             controls=np.concatenate([np.asarray(ln["controls"], float) for ln in solved])
             if solved else np.empty((0, 0)),
             nominal_states=np.concatenate([np.asarray(ln["nominal_states"], float)
                                            for ln in solved]) if solved else np.empty((0, 0)))
    return buffer.getvalue()


def _plans_of(arrays) -> dict[str, Plan]:
    """The plans of :func:`_arrays`' file, by id in file order."""
    plans, c, s = {}, 0, 0
    for k, pid in enumerate(arrays["plan_id"].tolist()):
        steps = int(arrays["n_steps"][k])
        controls = states = None
        if steps >= 0:
            controls = arrays["controls"][c: c + steps]
            states = arrays["nominal_states"][s: s + steps + 1]
            c, s = c + steps, s + steps + 1
        plans[pid] = Plan(pid, int(arrays["problem_index"][k]), int(arrays["plan_index"][k]),
                          arrays["x_init"][k], controls, states)
    return plans


def _write_atomic(path: Path, data: bytes) -> None:
    partial_path = path.with_name(path.name + ".part")
    partial_path.write_bytes(data)
    os.replace(partial_path, path)


@dataclass(frozen=True, eq=False)
class Plan:
    """One line of ``plans.jsonl``, as numbers (``controls`` None: its problem was unsolved)."""

    plan_id: str
    problem_index: int
    plan_index: int
    x_init: np.ndarray
    controls: np.ndarray | None
    nominal_states: np.ndarray | None = None

    @property
    def n_steps(self) -> int:
        return 0 if self.controls is None else len(self.controls)


@dataclass(frozen=True, eq=False)
class PlanSet:
    """An export read back: its plans by id (in file order) and the plans' SHA-256."""

    plans: dict[str, Plan]
    sha256: str
    n_problems: int


def read_export(directory: Path, config: ExperimentConfig) -> PlanSet:
    """The plans of export ``directory``, checked against its manifest and against ``config``.

    Raises
    ------
    ValueError
        One line: a missing file, a hash that does not match the manifest's (the plans were
        edited), a config that differs from the one the plans were made for (naming the
        field), or a plan that is not one of ``config``'s calibration plans.
    """
    refuse_matched(config)
    try:
        manifest = json.loads((directory / MANIFEST_NAME).read_text())
        data = (directory / PLANS_NAME).read_bytes()
        arrays = (directory / ARRAYS_NAME).read_bytes()
    except OSError as err:
        raise ValueError(f"--plans {directory}: cannot read {err.filename} "
                         f"({err.strerror.lower()})") from None
    except json.JSONDecodeError:
        raise ValueError(f"--plans {directory}: {MANIFEST_NAME} is not JSON") from None
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
        raise ValueError(f"--plans {directory}: not a plan export (no {FORMAT} manifest)")
    sha = hashlib.sha256(data).hexdigest()
    for name, content, key in ((PLANS_NAME, data, "plans_sha256"),
                               (ARRAYS_NAME, arrays, "arrays_sha256")):
        if hashlib.sha256(content).hexdigest() != manifest.get(key):
            raise ValueError(f"--plans {directory}: {name} does not match the manifest's "
                             "sha256 (it was changed after export-plans wrote it)")
    found = identity_mismatch(manifest.get("plans_depend_on", {}), plans_identity(config))
    if found:
        raise ValueError(f"--plans {directory}: made for another config or planner: {found}")
    with np.load(io.BytesIO(arrays), allow_pickle=False) as loaded:
        plans = _plans_of({key: loaded[key] for key in loaded.files})  # each read once
    _check_rollouts(plans.values(), build.nominal_model(config.system), directory)
    return PlanSet(plans, sha, int(manifest["n_problems"]))


def _check_rollouts(plans, nominal, directory: Path, rtol: float = 1e-6) -> None:
    """Refuse nominal states that are not the controls' rollout through ``nominal``.

    They are used as they are (the export rolled each plan out as ``calibrate`` does, so the
    file route computes ``calibrate``'s numbers exactly); the check re-rolls every plan in
    one batch (padded to the longest; a rollout's prefix does not depend on later controls),
    which a learned model computes equal only to rounding, hence the tolerance.
    """
    planned = [p for p in plans if p.controls is not None]
    if not planned:
        return
    longest = max(p.n_steps for p in planned)
    controls = np.zeros((len(planned), longest, nominal.control_dim))
    for i, plan in enumerate(planned):
        controls[i, : plan.n_steps] = plan.controls
    rolled = nominal.rollout(np.stack([p.x_init for p in planned]), controls)
    for plan, states in zip(planned, rolled, strict=True):
        mine = states[: plan.n_steps + 1]
        if (plan.nominal_states is None or plan.nominal_states.shape != mine.shape
                or not np.allclose(plan.nominal_states, mine, rtol=rtol, atol=rtol)):
            raise ValueError(f"--plans {directory}: plan {plan.plan_id}'s nominal_states are "
                             "not its controls' rollout through the nominal model")
