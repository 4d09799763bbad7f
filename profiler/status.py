"""A one-line status of a running mission, for a live display (`profiler run`) or a
progress bar (`profiler simulate`): state, segment, depth, target, piston, time left."""
from __future__ import annotations

import math

from profiler.brain import Tick

__all__ = ["status_line"]


def _minutes(seconds: float) -> str:
    seconds = max(0, int(math.ceil(seconds)))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m:02d}:{s:02d}"


def status_line(tick: Tick, segment_count: int | None = None,
                time_left_s: float | None = None) -> str:
    """E.g. `hold 3/9  depth 1.502 m -> 1.500 m  piston +2.31 mm  left 05:12`.

    Depth is the estimate (the reading is noisy), "-" while there is none; the target is
    left out when there is none (surfacing). `segment_count` shows the segment as i/n
    (1-based); `time_left_s` is whatever the caller counts down (the mission's time limit,
    the segment's duration), left out when None.
    """
    parts = [tick.state]
    if tick.segment is not None:
        parts[0] += f" {tick.segment + 1}/{segment_count}" if segment_count else f" {tick.segment + 1}"
    depth = "-" if tick.depth_est_m is None else f"{tick.depth_est_m:.3f} m"
    if tick.target_depth_m is not None:
        depth += f" -> {tick.target_depth_m:.3f} m"
    parts.append(f"depth {depth}")
    parts.append("piston -" if tick.piston_est_mm is None else f"piston {tick.piston_est_mm:+.2f} mm")
    if time_left_s is not None and math.isfinite(time_left_s):
        parts.append(f"left {_minutes(time_left_s)}")
    return "  ".join(parts)
