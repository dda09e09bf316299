"""Reading what a robot did: the executions file, checked and put on the plans' time grid.

Two formats, told apart by the file's extension:

* **JSON Lines** (``.jsonl``): one object per execution, ``{"plan_id": "p3-0", "states":
  [[x, y, theta], ...]}``; ``states[k]`` is the state at step ``k`` (time ``k·Δt``), unless
  the object also gives ``"times"`` (seconds since the plan's first control, one per state,
  increasing), in which case the states are resampled onto the grid.
* **CSV** (``.csv``): a header ``plan_id,step,<state names>`` (or ``plan_id,time,...``), one
  row per recorded state, the state columns named as the model names them
  (``plans.jsonl``'s ``state_names``, in any order). Consecutive rows of one ``plan_id`` form
  one execution; a row whose step (or time) is not after the previous row's starts another.

A plan may be executed several times (repeated runs): its problem's score is the largest over
every execution of every plan, as for a stochastic simulated system. The rules:

* **Aborted runs count.** An execution that ends before the plan does (fewer than ``T + 1``
  steps, or a last time before ``T·Δt``: a crash, a safety stop) makes its problem's score
  ``+inf``; it is kept, never dropped, since dropping failures would inflate the coverage.
* **Resampling** onto the grid ``0, Δt, ..., T·Δt`` is linear interpolation between the
  recorded times, after unwrapping the model's angle coordinates (jumps larger than π are
  taken as wraps) and shifting them by a multiple of 2π to the plan's start. Grid times before
  the first recorded time are not covered and are an error, never an extrapolation; so is a
  step-indexed record whose steps do not run 0, 1, 2, ... without a gap.
* **Every plan is accounted for.** A plan with controls and no execution is an error naming
  the ids; with ``missing="infinite"`` such a plan scores ``+inf`` instead (as if aborted).
* **Bad lines are errors naming the line**: an unknown ``plan_id`` (or one whose problem had
  no plan), a wrong number of state coordinates, a NaN or infinite value, more states than the
  plan has steps, times that do not increase, and a start further than ``start_tolerance``
  from the plan's ``x_init`` in some coordinate (angles compared modulo 2π; default
  :data:`START_TOLERANCE`). The start's deviation still enters the score: the tolerance only
  catches an execution filed under the wrong plan.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from cct_drake.workflows.plan_export import Plan, PlanSet

START_TOLERANCE = 0.05
"""Default largest difference, in any state coordinate, between an execution's first state
and its plan's ``x_init``."""

_TIME_RTOL = 1e-6
"""A grid time within this fraction of Δt of the record's end is covered by it."""


class ExecutionsError(ValueError):
    """A bad executions file; one line naming the file and the line."""


@dataclass(frozen=True, eq=False)
class Execution:
    """One execution of a plan on the grid: ``states`` ``(k + 1, n)``, ``k <= T``; ``aborted``
    when ``k < T`` (the record ends before the plan does)."""

    plan_id: str
    states: np.ndarray
    aborted: bool


@dataclass(frozen=True)
class Model:
    """What the reader needs of the nominal model: its ``dt``, state names and angles."""

    dt: float
    state_names: tuple[str, ...]
    angle_indices: tuple[int, ...]


def read_executions(path: Path, plans: PlanSet, model: Model, missing: str = "error",
                    start_tolerance: float = START_TOLERANCE) -> dict[str, list[Execution]]:
    """Every plan's executions (plans with controls only), in the plans' order.

    Parameters
    ----------
    path : Path
        ``.jsonl`` or ``.csv`` (the module docstring).
    plans : PlanSet
    model : Model
    missing : {"error", "infinite"}
        A planned plan without an execution: an error naming the ids, or scored ``+inf``
        (an empty, aborted execution).
    start_tolerance : float

    Raises
    ------
    ExecutionsError
        One line naming the file and the line (or the missing plan ids).
    """
    path = Path(path)
    if missing not in ("error", "infinite"):
        raise ExecutionsError(f"--missing must be 'error' or 'infinite', got {missing!r}")
    if path.suffix == ".jsonl":
        records = _jsonl_records(path)
    elif path.suffix == ".csv":
        records = _csv_records(path, model)
    else:
        raise ExecutionsError(f"--executions {path}: the name must end in .jsonl or .csv")
    out = {pid: [] for pid, plan in plans.plans.items() if plan.controls is not None}
    for where, pid, states, times in records:
        plan = _plan_of(plans, pid, where)
        out[pid].append(_on_grid(plan, states, times, model, start_tolerance, where))
    if not any(out.values()) and out:
        raise ExecutionsError(f"--executions {path}: no executions in the file")
    absent = [pid for pid, runs in out.items() if not runs]
    if absent and missing == "error":
        shown = ", ".join(absent[:5]) + (f" and {len(absent) - 5} more" if len(absent) > 5
                                         else "")
        raise ExecutionsError(f"--executions {path}: {len(absent)} planned plans have no "
                              f"execution ({shown}); pass --missing infinite to score them "
                              "+inf")
    for pid in absent:
        out[pid].append(Execution(pid, np.empty((0, len(model.state_names))), True))
    return out


def _plan_of(plans: PlanSet, pid, where: str) -> Plan:
    if not isinstance(pid, str):
        raise ExecutionsError(f"{where}: plan_id must be a string, got {pid!r}")
    plan = plans.plans.get(pid)
    if plan is None:
        raise ExecutionsError(f"{where}: unknown plan_id {pid!r} (not in plans.jsonl)")
    if plan.controls is None:
        raise ExecutionsError(f"{where}: plan {pid!r} has no controls (its problem was not "
                              "solved), so it cannot have been executed")
    return plan


def _jsonl_records(path: Path):
    """``(where, plan_id, states, times or None)`` of every non-blank line."""
    with path.open() as lines:
        for number, text in enumerate(lines, start=1):
            if not text.strip():
                continue
            where = f"{path} line {number}"
            try:
                record = json.loads(text)
            except json.JSONDecodeError as err:
                raise ExecutionsError(f"{where}: not JSON ({err.msg})") from None
            if not isinstance(record, dict) or "states" not in record:
                raise ExecutionsError(f'{where}: expected {{"plan_id": ..., "states": ...}}')
            unknown = set(record) - {"plan_id", "states", "times"}
            if unknown:
                raise ExecutionsError(f"{where}: unknown keys {sorted(unknown)}")
            times = record.get("times")
            yield (where, record.get("plan_id"), _matrix(record["states"], where),
                   None if times is None else _vector(times, where))


def _matrix(values, where: str) -> np.ndarray:
    try:
        states = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ExecutionsError(f"{where}: states must be a list of equally long lists of "
                              "numbers") from None
    if states.ndim != 2 or len(states) == 0:
        raise ExecutionsError(f"{where}: states must be a non-empty list of states, got shape "
                              f"{states.shape}")
    return states


def _vector(values, where: str) -> np.ndarray:
    try:
        times = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ExecutionsError(f"{where}: times must be a list of numbers") from None
    if times.ndim != 1:
        raise ExecutionsError(f"{where}: times must be a list of numbers")
    return times


def _csv_records(path: Path, model: Model):
    """The executions of a CSV file (the module docstring), as :func:`_jsonl_records`
    (parsed by pandas' C reader, whose numbers round-trip exactly: tested)."""
    with path.open(newline="") as handle:
        header = next(csv.reader(handle), None)
    if header is None:
        raise ExecutionsError(f"--executions {path}: the file is empty")
    clock, columns = _csv_columns(header, model, path)
    try:
        table = pd.read_csv(path, dtype={"plan_id": str},
                            skip_blank_lines=False)
    except pd.errors.ParserError as err:
        raise ExecutionsError(f"--executions {path}: {_one_line(err)}") from None
    lines = np.arange(len(table)) + 2
    blank = table.isna().all(axis=1).to_numpy()
    table, lines = table[~blank], lines[~blank]
    values = table.iloc[:, [1, *columns]].apply(pd.to_numeric, errors="coerce").to_numpy(float)
    bad = ~np.isfinite(values).all(axis=1)
    if bad.any():
        raise ExecutionsError(f"{path} line {lines[np.argmax(bad)]}: a field is missing, not a "
                              "number, NaN or infinite")
    ids = table["plan_id"].to_numpy()
    ticks = values[:, 0]
    starts = np.flatnonzero(np.r_[True, (ids[1:] != ids[:-1]) | (ticks[1:] <= ticks[:-1])])
    for begin, stop in zip(starts, [*starts[1:], len(ids)], strict=True):
        yield _csv_execution((f"{path} line {lines[begin]}", ids[begin]),
                             ticks[begin:stop], values[begin:stop, 1:], clock)


def _one_line(err: Exception) -> str:
    return " ".join(str(err).split())


def _csv_columns(header: list[str], model: Model, path: Path) -> tuple[str, list[int]]:
    """The clock column (``step`` or ``time``) and the column of each state coordinate."""
    if len(header) < 2 or header[0] != "plan_id" or header[1] not in ("step", "time"):
        raise ExecutionsError(f"{path} line 1: the header must start plan_id,step or "
                              f"plan_id,time, got {','.join(header[:2])}")
    names = header[2:]
    if sorted(names) != sorted(model.state_names) or len(set(names)) != len(names):
        raise ExecutionsError(f"{path} line 1: state columns {names}, the model's states are "
                              f"{list(model.state_names)}")
    return header[1], [header.index(name) for name in model.state_names]


def _csv_execution(start, ticks: np.ndarray, states: np.ndarray, clock: str):
    where, pid = start
    if clock == "time":
        return where, pid, states, ticks
    if np.any(ticks != np.arange(len(ticks))):
        raise ExecutionsError(f"{where}: the steps of plan {pid!r} must run 0, 1, 2, ... "
                              "without a gap (a grid step the record does not cover)")
    return where, pid, states, None


def _on_grid(plan: Plan, states: np.ndarray, times, model: Model, start_tolerance: float,
             where: str) -> Execution:
    """One record checked and put on the plan's grid (the module docstring's rules)."""
    n = len(model.state_names)
    if states.shape[1] != n:
        raise ExecutionsError(f"{where}: states have {states.shape[1]} coordinates, the model "
                              f"has {n} ({', '.join(model.state_names)})")
    if not np.all(np.isfinite(states)):
        raise ExecutionsError(f"{where}: a state is NaN or infinite")
    states = _unwrapped(states, model.angle_indices, plan.x_init)
    if times is None:
        if len(states) > plan.n_steps + 1:
            raise ExecutionsError(f"{where}: {len(states)} states, the plan has "
                                  f"{plan.n_steps + 1} (steps 0..{plan.n_steps})")
        grid_states = states
    else:
        grid_states = _resampled(states, times, model.dt, plan.n_steps, where)
    _check_start(grid_states[0], plan, model, start_tolerance, where)
    return Execution(plan.plan_id, grid_states, len(grid_states) < plan.n_steps + 1)


def _unwrapped(states: np.ndarray, angles: tuple[int, ...], x_init: np.ndarray) -> np.ndarray:
    """The angle coordinates made continuous and shifted by ``2πk`` to start near
    ``x_init``'s (left bit for bit as they are when already so)."""
    states = states.copy()
    for i in angles:
        column = states[:, i]
        if np.any(np.abs(np.diff(column)) > math.pi):
            column = np.unwrap(column)
        turns = round((column[0] - x_init[i]) / (2 * math.pi))
        states[:, i] = column - 2 * math.pi * turns if turns else column
    return states


def _resampled(states: np.ndarray, times: np.ndarray, dt: float, n_steps: int,
               where: str) -> np.ndarray:
    """The record's states at the grid times it covers (linear interpolation)."""
    if len(times) != len(states):
        raise ExecutionsError(f"{where}: {len(times)} times for {len(states)} states")
    if not np.all(np.isfinite(times)):
        raise ExecutionsError(f"{where}: a time is NaN or infinite")
    if np.any(np.diff(times) <= 0):
        raise ExecutionsError(f"{where}: times must increase")
    tol = _TIME_RTOL * dt
    if times[0] > tol:
        raise ExecutionsError(f"{where}: the record starts at t={times[0]:g} s, after the "
                              "plan's start (t=0): the grid is not covered there")
    grid = np.arange(n_steps + 1) * dt
    grid = np.minimum(grid[grid <= times[-1] + tol], times[-1])
    grid[0] = max(grid[0], times[0])
    return np.stack([np.interp(grid, times, states[:, i]) for i in range(states.shape[1])],
                    axis=1)


def _check_start(first: np.ndarray, plan: Plan, model: Model, tolerance: float,
                 where: str) -> None:
    gap = np.abs(first - plan.x_init)
    for i in model.angle_indices:
        gap[i] = abs(math.remainder(first[i] - plan.x_init[i], 2 * math.pi))
    worst = int(np.argmax(gap))
    if gap[worst] > tolerance:
        raise ExecutionsError(f"{where}: the execution starts at {model.state_names[worst]}="
                              f"{first[worst]:g}, the plan's x_init has "
                              f"{plan.x_init[worst]:g} (more than the start tolerance "
                              f"{tolerance:g} apart)")
