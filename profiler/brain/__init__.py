"""The float's brain: what runs on the float every tick, and what it is configured with
(docs/design.md#the-tick). It imports hal and common, and nothing else of profiler.

By job:

- `tick`         `Brain`: one tick = the readings, estimate, learn, supervise, decide, control
- `estimation`   the depth and piston Kalman filters
- `control`      the paper's cascade: PI/PID on the depth, P on the piston (Table 1)
- `model`        the linear model the brain believes (eq. 9, 10) and its discretisation
- `trajectory`   the planner: the fastest rest-to-rest move on the model (a linear programme)
- `tracking`     the project's controller: a planned move, feedforward and feedback
- `learning`     what the brain learns of its float in flight
- `executive`    the state machine that runs a mission's segments
- `experiment`   the identification experiments' trials, run by the executive
- `supervisor/`  the safety supervisor: a detector per fault
- `link`         when the serial link cannot be trusted: the link's counters, checked every tick
- `mission`      the mission file
- `config`       the float configuration: everything the brain believes about the float
- `records`      the records a tick produces (the tick, the events, the loop's timing)

`from profiler.brain import Brain` loads the brain's tick when it is first asked for, so that
a tool that only reads a configuration, a mission or the records does not load the filters
and the planner (scipy).
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from profiler.brain.tick import Brain

__all__ = ["Brain"]


def __getattr__(name: str) -> Any:
    if name == "Brain":
        from profiler.brain.tick import Brain

        return Brain
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
