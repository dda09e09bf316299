"""Per-task random streams derived from the config's seed.

Every random draw of a batch run comes from a generator keyed by *what it is for* — the role of
the problem (calibration or test), its index, and the purpose of the draw — through numpy's
``SeedSequence`` spawn keys. Results therefore depend only on the config, never on how tasks
are split across workers or in what order they finish.
"""

from __future__ import annotations

import numpy as np

_ROLES = {"calibration": 0, "test": 1, "selection": 2}
_PURPOSES = {"problem": 0, "plan": 1, "execute": 2, "baseline": 3, "execute-baseline": 4,
             "pilot": 5, "matched": 6}


def task_rng(seed: int, role: str, index: int, purpose: str, *extra: int) -> np.random.Generator:
    """Generator for one purpose of one problem.

    Parameters
    ----------
    seed : int
        The config's seed.
    role : {"calibration", "test", "selection"}
        ``selection``: problems drawn to judge the ``auto`` score's candidates, apart from
        both sets.
    index : int
        Problem index within its role.
    purpose : str
        One of ``problem``, ``plan``, ``execute``, ``baseline``, ``execute-baseline``,
        ``pilot``, ``matched``.
        ``pilot`` and ``matched``: the deployment-matched calibration's plans and executions.
    *extra : int
        Further keys (attempt number, system index, alpha index).
    """
    key = (_ROLES[role], int(index), _PURPOSES[purpose], *(int(e) for e in extra))
    return np.random.default_rng(np.random.SeedSequence(entropy=int(seed), spawn_key=key))
