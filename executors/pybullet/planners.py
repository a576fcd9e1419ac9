"""Motion planners by name: foonkit's RRT-Connect (:mod:`.planner`) or OMPL's
(:mod:`.ompl_planner`), which builds on the first's validity checks; this module sits above
both, so neither imports the other's way back."""

from __future__ import annotations

from ...errors import UnknownName
from .planner import Planner, RRTConnect

#: The planner names ``foonkit execute --planner`` takes.
PLANNER_NAMES = ("rrtconnect", "ompl")


def make_planner(name: str) -> Planner:
    """A planner by name: ``rrtconnect`` (foonkit's) or ``ompl`` (OMPL's RRTConnect)."""
    if name == "rrtconnect":
        return RRTConnect()
    if name == "ompl":
        from .ompl_planner import OMPLRRTConnect

        return OMPLRRTConnect()
    raise UnknownName("planner", name, list(PLANNER_NAMES))
