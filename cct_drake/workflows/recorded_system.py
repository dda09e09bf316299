"""The true system of a calibration made from recorded executions (``name: recorded``).

A robot the package does not simulate is known only by what it did: the plans it was handed
(``plans.jsonl``, :mod:`cct_drake.workflows.plan_export`) and the executions it sent back
(:mod:`cct_drake.workflows.recorded`). A calibration made from them is bound to both files by
their SHA-256, so it certifies plans of its own config and planner and can be traced to the
exact record it was measured on. It cannot execute a new plan: ``solve`` with such a
calibration plans and certifies, and reports no true execution.
"""

from __future__ import annotations

from cct_drake.workflows.systems import TrueSystem

RECORDED = "recorded"
"""The ``true_system.name`` of a calibration made from recorded executions."""


class RecordedExecutions:
    """Stands where a true system's dynamics stand in a calibration's identity and metadata.

    Parameters
    ----------
    plans_sha256 : str
        SHA-256 of the ``plans.jsonl`` the robot was handed.
    executions_sha256 : str or None
        SHA-256 of the executions file it sent back (None in an export's manifest, before
        there is one).
    """

    name = RECORDED
    stochastic = False

    def __init__(self, plans_sha256: str, executions_sha256: str | None = None):
        self.plans_sha256 = plans_sha256
        self.executions_sha256 = executions_sha256

    def identity(self) -> dict:
        """``{name: recorded, plans_sha256, executions_sha256}`` (the latter when known)."""
        out = {"name": RECORDED, "plans_sha256": self.plans_sha256}
        if self.executions_sha256 is not None:
            out["executions_sha256"] = self.executions_sha256
        return out

    def describe(self) -> dict:
        return self.identity()

    def rollout(self, x0, controls, rng=None):
        raise ValueError("a recorded calibration has no true system to execute a plan on; "
                         "execute it on the robot and compare with its nominal states")


def recorded_system(plans_sha256: str, executions_sha256: str | None = None) -> TrueSystem:
    """The labelled true system ``recorded`` of the given files (one execution counted per
    record; repeated runs of a plan are several records)."""
    return TrueSystem(RECORDED, RecordedExecutions(plans_sha256, executions_sha256))


def is_recorded(true_system_identity: dict) -> bool:
    """Whether a calibration identity's ``true_system`` is a recorded one."""
    return true_system_identity.get("name") == RECORDED


def from_identity(true_system_identity: dict) -> TrueSystem:
    """The recorded system an identity's ``true_system`` names (one-line error otherwise)."""
    try:
        return recorded_system(true_system_identity["plans_sha256"],
                               true_system_identity["executions_sha256"])
    except KeyError as err:
        raise ValueError(f"the calibration's recorded true system has no {err.args[0]}") from None
