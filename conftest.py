"""Collection rules for the whole tree: the OMPL planners' doctest needs the optional ``ompl``
package; without it, that module's doctest is not collected and tests/test_ompl.py reports
the one skip."""

import importlib.util

collect_ignore = [] if importlib.util.find_spec("ompl") else ["cct_drake/planners/ompl.py"]
