"""The ``deployment-matched`` method: building its calibration (:mod:`cct_drake.conformal.matched`).

For each true system, score and level ``α`` of the config (``evaluation.alphas``):

1. *Pilot split* ``A`` (the first ``calibration.pilot_fraction`` of the calibration
   problems): the paper's scores (max over ``plans_per_problem`` plans of the original
   problem, :mod:`~cct_drake.workflows.calibration.problem_scores`) give a first radius
   ``r_0`` = their conformal quantile; a fitted score's shape is fitted on ``A``. Then
   ``calibration.pilot_iterations`` fixed-point rounds: plan every ``A`` problem on the problem
   tightened by ``r_k`` with the deployed planner, execute each found plan, and take ``r_{k+1}``
   = the conformal quantile of those one-plan scores (half ``r_k`` when too few problems had
   a plan for a finite quantile: the radius was too large to plan at). The pilot is the
   smallest tested radius whose plans' quantile lies below it (:func:`choose_pilot`), widened
   by ``calibration.pilot_margin``, so that the quantile measured on ``B``, which estimates
   the same thing on other problems, usually lies below it and every returned plan is
   certified.
2. *Matched split* ``B`` (the other problems): plan each on the problem tightened by the
   pilot, execute a found plan, and keep its score. The quantile of the found scores is the
   certificate's radius ``q_α``.

``auto`` (:mod:`~cct_drake.workflows.calibration.auto_score`) chooses its candidate per level
on ``A`` (its fit split here) and the selection problems, before step 1; each chosen candidate then
goes through both steps at the levels it was chosen at.

Everything the pilot depends on comes from ``A``, so ``B`` and the test problems are
exchangeable given it (the argument is in :mod:`cct_drake.conformal.matched`). Each planning
call and execution draws from its own :func:`~cct_drake.workflows.batch.seeds.task_rng` stream, and
with a result store every problem's scores of every round are stored as they finish.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import partial

import numpy as np

from cct_drake.config import (
    PILOT_OPTIONS,
    AutoScoreConfig,
    CalibrationConfig,
    ExperimentConfig,
    candidate_key,
    owner_of,
)
from cct_drake.conformal import LevelwiseCalibration, MatchedCalibration, MatchedLevel, Score
from cct_drake.conformal.levels import level_key
from cct_drake.conformal.quantile import conformal_quantile
from cct_drake.controllers import execute
from cct_drake.dynamics import Dynamics
from cct_drake.workflows import build
from cct_drake.workflows.batch.executors import Executor
from cct_drake.workflows.batch.pool import run_tasks
from cct_drake.workflows.batch.seeds import task_rng
from cct_drake.workflows.batch.store import ResultStore, calibration_task_key
from cct_drake.workflows.calibration.auto_score import choose_scores
from cct_drake.workflows.calibration.identity import calibration_identity
from cct_drake.workflows.calibration.method import Method
from cct_drake.workflows.calibration.problem_scores import (
    ProblemScores,
    calibration_keys,
    calibration_metadata,
    score_problems,
)

Key = tuple[str, str]
"""``(true system label, score name)``."""


def _code(key: Key) -> str:
    return f"{key[0]}|{key[1]}"


def deployed_scores(config: ExperimentConfig, scores: dict[Key, Score],
                    radii: dict[Key, list[float]], purpose: str, round_: int,
                    index: int) -> dict[str, list[float | None]]:
    """One deployed plan per true system, score and level on calibration problem ``index``.

    The problem is tightened by ``radii[key][a]`` (the tube of ``scores[key]``), planned with
    ``config.planner`` and, when a plan is found, executed on the true system; the entry is
    the plan's score (the max over noise draws), or None without a plan or with an infinite
    radius. Keys are ``"label|score"`` (JSON-ready for the store).
    """
    nominal = build.nominal_model(config.system)
    planner = build.make_planner(config.planner, nominal)
    law = build.tracking_law(config, nominal)
    problem = build.sample_problem(config, "calibration", index)
    systems = {s.label: (i, s) for i, s in enumerate(build.true_systems(config.system))}
    names = [spec.name for spec in config.calibration.score]
    out = {}
    for key, score in scores.items():
        s, system = systems[key[0]]
        c = names.index(owner_of(key[1]))
        row = []
        for a, radius in enumerate(radii[key]):
            if math.isinf(radius):
                row.append(None)
                continue
            tight = score.tightened(problem, radius)
            plan = planner.plan(tight, task_rng(config.seed, "calibration", index, purpose,
                                                round_, s, c, a, 0))
            if not plan.found:
                row.append(None)
                continue
            # the planner's own nominal re-rollout, tracked under the config's law
            tracked = law.track(plan.controls, plan.nominal_states)
            worst = 0.0
            for d in range(system.draws):
                rng = task_rng(config.seed, "calibration", index, purpose, round_, s, c, a, 1 + d)
                true_states = execute(system.dynamics, tracked, problem.x_init, rng)
                worst = max(worst, score.score(tracked.nominal_states, true_states))
            row.append(worst)
        out[_code(key)] = row
    return out


def _round(config, scores, radii, purpose, round_, indices, workers, progress, store,
           executor) -> list[dict]:
    """:func:`deployed_scores` of every problem in ``indices``, stored under a key that names
    the radii (a round with other radii is another set of tasks)."""
    record = None
    if store is not None:
        key = calibration_task_key(
            config, purpose=purpose, round=round_, radii={_code(k): v for k, v in radii.items()},
            scores={_code(k): s.to_dict() for k, s in scores.items()})
        record = store.phase(f"calibration-{purpose}", key)
    return run_tasks(partial(deployed_scores, config, scores, radii, purpose, round_), indices,
                     workers, desc=f"calibration ({purpose} {round_})" if purpose == "pilot"
                     else "calibration (matched)", progress=progress, executor=executor,
                     record=record)


def _quantiles(rows: list[dict], key: Key, alphas: list[float],
               delta: float | None = None) -> list[float]:
    """Per level, the conformal quantile (PAC with ``delta``) of the found plans' scores of
    ``rows``."""
    values = [[r[_code(key)][a] for r in rows if r[_code(key)][a] is not None]
              for a in range(len(alphas))]
    return [conformal_quantile(v, alpha, delta) for v, alpha in zip(values, alphas, strict=True)]


def _next_radii(radii: list[float], quantiles: list[float]) -> list[float]:
    """The next fixed-point radii: the round's quantiles, or half the radius where too few
    pilot problems had a plan for a finite quantile (the radius was too large to plan at)."""
    return [q if math.isfinite(q) else r / 2 for r, q in zip(radii, quantiles, strict=True)]


def choose_pilot(tested: list[tuple[float, float]], first: float, margin: float) -> float:
    """The pilot radius from the pilot split's rounds ``(radius r, quantile q_A(r))``.

    A radius is *self-consistent* when the one-plan scores of the plans made at it have their
    quantile below it (``q_A(r) <= r``): the matched quantile measured at it on other problems
    then usually lies below it too, and every returned plan is certified. The pilot is the
    smallest self-consistent radius, widened to ``(1 + margin)·q_A(r)`` when that is larger.
    Without one, it is ``(1 + margin)`` times the last finite quantile (the rounds were still
    climbing), or ``(1 + margin)·first`` (the paper's radius on the pilot split) when no
    round was run; infinite when nothing was ever found.
    """
    consistent = [(r, q) for r, q in tested if math.isfinite(q) and q <= r]
    if consistent:
        r, q = min(consistent)
        return max(r, (1.0 + margin) * q)
    finite = [q for _, q in tested if math.isfinite(q)]
    if finite:
        return (1.0 + margin) * finite[-1]
    return (1.0 + margin) * first if not tested else math.inf


def calibrate_matched(
    config: ExperimentConfig, workers: int | None = None, progress: bool = True,
    store: ResultStore | None = None, executor: Executor | None = None,
) -> dict[Key, MatchedCalibration | LevelwiseCalibration]:
    """One :class:`MatchedCalibration` per true system and score (see the module docstring);
    for ``auto``, a :class:`~cct_drake.conformal.LevelwiseCalibration` holding, per level, the
    matched level of the candidate it chose there (that of the listed score when the candidate
    is one: the same plans, not a second set)."""
    pool = (workers, progress, store, executor)
    run = _Run.of(config)
    first = score_problems(config, run.pilot_split, *pool)
    targets, choices = _targets(config, first, run.nominal, run.n_a, *pool)
    scores, initial = _first_radii(run, first, targets)
    pilots, history, tested = _pilot_rounds(run, scores, initial, pool)
    rows = _round(config, scores, pilots, "matched", 0, run.matched_split, *pool)
    metadata = {label: calibration_metadata(config, system, run.nominal,
                                            [r.n_plans for r in first], len(run.matched_split))
                for label, system in run.systems.items()}
    calibrations = {}
    for key, score in scores.items():
        pilot = dict(zip(PILOT_METADATA, (history[key], tested[key], [0, run.n_a],
                                          [run.n_a, config.calibration.n_problems]),
                         strict=True))
        calibrations[key] = _matched(run, key, score, targets[key][1], pilots[key], rows,
                                     {**metadata[key[0]], **pilot})
    for (label, name), choice in choices.items():
        calibrations[label, name] = _levelwise(run, label, name, *choice, calibrations,
                                               metadata[label])
    return {key: calibrations[key] for key in calibration_keys(config)}  # auto/NAME left out


@dataclass(frozen=True)
class _Run:
    """What every step of :func:`calibrate_matched` reads of the config."""

    config: ExperimentConfig
    nominal: Dynamics
    alphas: list[float]
    n_a: int
    systems: dict
    specs: dict

    @classmethod
    def of(cls, config: ExperimentConfig) -> _Run:
        return cls(config, build.nominal_model(config.system), list(config.evaluation.alphas),
                   config.calibration.n_pilot(),
                   {s.label: s for s in build.true_systems(config.system)},
                   {s.name: s for s in config.calibration.score})

    @property
    def pilot_split(self) -> range:
        return range(self.n_a)

    @property
    def matched_split(self) -> range:
        return range(self.n_a, self.config.calibration.n_problems)

    def identity(self, label: str, score_name: str) -> dict:
        """The identity of the calibration of true system ``label`` and listed score."""
        return calibration_identity(self.config, DEPLOYMENT_MATCHED, self.systems[label],
                                    self.specs[score_name], [self.config.planner],
                                    self.nominal)


def _first_radii(run: _Run, first: list[ProblemScores], targets: dict
                 ) -> tuple[dict[Key, Score], dict[Key, list[float]]]:
    """Each target's score (a fitted shape fitted on ``A``) and its first radius per level:
    the paper's quantile of the pilot split's scores (infinite at a level it is not made
    for)."""
    planned = [r for r in first if r.n_plans > 0]
    scores, radii = {}, {}
    for key, (spec, levels) in targets.items():
        envelopes = np.stack([r.envelopes[key[0]][key[1]] for r in first])
        score = build.make_score(spec, run.nominal, envelopes if spec.fitted else None,
                                 np.arange(run.n_a))
        scores[key] = score
        sup = [r.score(score, *key) for r in planned]
        radii[key] = [conformal_quantile(sup, alpha, run.config.calibration.pac_delta)
                      if a in levels else math.inf for a, alpha in enumerate(run.alphas)]
    return scores, radii


def _pilot_rounds(run: _Run, scores: dict[Key, Score], initial: dict[Key, list[float]],
                  pool: tuple) -> tuple[dict, dict, dict]:
    """The fixed-point rounds on ``A`` and the pilot each level chooses from them.

    Returns the pilots (per target, per level), the radii of every round (``history``, the
    first radii first) and the ``(radius, quantile)`` pairs tested at each level.
    """
    cal = run.config.calibration
    radii = dict(initial)
    history = {key: [r] for key, r in initial.items()}
    tested = {key: [[] for _ in run.alphas] for key in scores}
    for round_ in range(1, cal.pilot_iterations + 1):
        rows = _round(run.config, scores, radii, "pilot", round_, run.pilot_split, *pool)
        for key in scores:
            quantiles = _quantiles(rows, key, run.alphas, cal.pac_delta)
            for a, pair in enumerate(zip(radii[key], quantiles, strict=True)):
                tested[key][a].append(pair)
            radii[key] = _next_radii(radii[key], quantiles)
            history[key].append(quantiles)
    pilots = {key: [choose_pilot(tested[key][a], initial[key][a], cal.pilot_margin)
                    for a in range(len(run.alphas))] for key in scores}
    return pilots, history, tested


def _matched(run: _Run, key: Key, score: Score, levels, pilots: list[float], rows: list[dict],
             metadata: dict) -> MatchedCalibration:
    """The matched calibration of one target from the matched split's ``rows``, at the
    level indices ``levels``."""
    matched_split = run.matched_split
    by_level = {}
    for a in levels:
        found = [(i, r[_code(key)][a]) for i, r in zip(matched_split, rows, strict=True)
                 if r[_code(key)][a] is not None]
        by_level[level_key(run.alphas[a])] = MatchedLevel(
            run.alphas[a], pilots[a], [s for _, s in found], [i for i, _ in found],
            len(matched_split) - len(found))
    return MatchedCalibration(by_level, run.nominal.name, score, metadata,
                              run.identity(key[0], owner_of(key[1])),
                              run.config.calibration.pac_delta)


def _levelwise(run: _Run, label: str, name: str, level_choices: list, sources: list[Key],
               splits: dict, calibrations: dict[Key, MatchedCalibration],
               metadata: dict) -> LevelwiseCalibration:
    """``auto``'s calibration: at each level, the matched level of the target it chose."""
    identity = run.identity(label, name)
    levels = {}
    for choice, source_key in zip(level_choices, sources, strict=True):
        source = calibrations[source_key]
        levels[choice.alpha] = MatchedCalibration(
            {choice.alpha: source.level(choice.alpha)}, run.nominal.name, source.score,
            {k: source.metadata[k] for k in PILOT_METADATA}, identity,
            run.config.calibration.pac_delta)
    auto = {**splits, "levels": [c.to_dict() for c in level_choices]}
    return LevelwiseCalibration(levels, run.nominal.name, name, {**metadata, "auto": auto},
                                identity)


PILOT_METADATA = ("pilot_history", "pilot_rounds", "pilot_split", "matched_split")
"""What a matched calibration's metadata records of its pilot rounds and splits."""


def _targets(config: ExperimentConfig, first: list, nominal, n_a: int, workers, progress, store,
             executor) -> tuple[dict, dict]:
    """What to calibrate, and auto's choices.

    Returns
    -------
    targets : dict
        ``(true system label, envelope key) -> (score config, level indices)``: every listed
        score at every level and, for ``auto``, each candidate it chose that is not a listed
        score, at the levels it was chosen at (under ``auto/NAME``).
    choices : dict
        ``(label, "auto") -> (LevelChoice list, source keys, splits)``, the source key of a
        level being the target whose matched level it is. The choice sees ``A`` and the
        selection problems only, so ``B`` stays exchangeable with the test problems whichever
        source a level takes.
    """
    every_level = range(len(config.evaluation.alphas))
    listed = [spec for spec in config.calibration.score if spec.name != AutoScoreConfig.name]
    targets, choices = {}, {}
    for system in build.true_systems(config.system):
        for spec in listed:
            targets[system.label, spec.name] = (spec, every_level)
        for spec in config.calibration.score:
            if spec.name != AutoScoreConfig.name:
                continue
            level_choices, splits = choose_scores(config, first, system.label, spec, nominal,
                                                  n_a, config.calibration.n_problems - n_a,
                                                  workers, progress, store, executor)
            sources = []
            for a, choice in enumerate(level_choices):
                same = next((s for s in listed if s == choice.chosen), None)
                key = (system.label, same.name if same else candidate_key(choice.chosen))
                if same is None:
                    targets[key] = (choice.chosen, [*targets.get(key, (None, []))[1], a])
                sources.append(key)
            choices[system.label, spec.name] = (level_choices, sources, splits)
    return targets, choices


def _identity_options(calibration: CalibrationConfig) -> dict:
    return {key: getattr(calibration, key) for key in PILOT_OPTIONS}


DEPLOYMENT_MATCHED = Method(
    MatchedCalibration.method, calibrate_matched, _identity_options, per_level=True,
    pools_planners=False,
    not_recorded="its plans are planned on a pilot radius measured on the robot first")
"""The deployment-matched method (:class:`~cct_drake.workflows.calibration.method.Method`)."""
