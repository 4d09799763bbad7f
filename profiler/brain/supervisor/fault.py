"""What a detector reports."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Fault:
    kind: str          # see FAULT_KINDS
    reason: str        # for the log and the operator: what was seen, with the numbers
    abort: bool        # False: rode through


#: What the supervisor can report; docs/faults.md lists how each is detected.
FAULT_KINDS = ("reading_out_of_range", "depth_outlier", "depth_frozen", "piston_outlier",
               "piston_frozen", "piston_invalid", "piston_stall", "neutral_drift",
               "neutral_out_of_reach", "not_rising", "ascent_timeout")
