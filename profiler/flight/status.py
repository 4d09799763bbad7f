"""A one-line status of a running mission, for a live display (`profiler run`) or a
progress bar (`profiler simulate`): state, segment, depth, target, piston, time left."""
from __future__ import annotations

import math

from profiler.brain.records import Tick

__all__ = ["ending", "reading_ages", "status_line"]


def _minutes(seconds: float) -> str:
    seconds = max(0, int(math.ceil(seconds)))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m:02d}:{s:02d}"


def status_line(tick: Tick, segment_count: int | None = None,
                time_left_s: float | None = None) -> str:
    """E.g. `hold 3/9  depth 1.502 m -> 1.500 m  piston +2.31 mm  left 05:12`.

    Depth is the estimate (the reading is noisy), "-" while there is none, marked "~" on a
    tick without a reading (the estimate alone, see reading_ages); the target is
    left out when there is none (surfacing). `segment_count` shows the segment as i/n
    (1-based); `time_left_s` is whatever the caller counts down (the mission's time limit,
    the segment's duration), left out when None.
    """
    parts = [tick.state]
    if tick.segment is not None:
        parts[0] += f" {tick.segment + 1}/{segment_count}" if segment_count else f" {tick.segment + 1}"
    # "~": this tick had no reading, the value is the estimate alone
    depth = "-" if tick.depth_est_m is None else \
        f"{'~' if tick.depth_m is None else ''}{tick.depth_est_m:.3f} m"
    if tick.target_depth_m is not None:
        depth += f" -> {tick.target_depth_m:.3f} m"
    parts.append(f"depth {depth}")
    parts.append("piston -" if tick.piston_est_mm is None else
                 f"piston {'~' if tick.piston_mm is None else ''}{tick.piston_est_mm:+.2f} mm")
    if time_left_s is not None and math.isfinite(time_left_s):
        parts.append(f"left {_minutes(time_left_s)}")
    return "  ".join(parts)


def ending(brain) -> list[str]:
    """What a finished run's summary must say besides the segments: the faults seen, the
    abort's cause, and whether the drop weight went. `brain` is a profiler.brain.Brain."""
    lines = []
    faults = brain.supervisor.faults
    if faults:
        kinds: dict[str, int] = {}
        for f in faults:
            kinds[f.kind] = kinds.get(f.kind, 0) + 1
        first = {}
        for f in faults:
            first.setdefault(f.kind, f)
        lines.append("faults: " + "; ".join(
            f"{k}{f' x{n}' if n > 1 else ''} ({'aborted' if first[k].abort else 'rode through'}: {first[k].reason})"
            for k, n in kinds.items()))
    cause = brain.executive.abort_reason
    if cause:
        lines.append(f"abort cause: {cause}")
    if brain.supervisor.drop_weight:
        lines.append(f"drop weight: RELEASED ({brain.supervisor.drop_reason.removeprefix('drop weight released: ')}): "
                     "recover the float and fit a new weight")
    elif cause:
        lines.append("drop weight: not released")
    if brain.executive.surfacing_unconfirmed:
        ascent = brain.supervisor.ascent
        where = ("no believable depth reading at all" if ascent.last_depth_m is None else
                 f"last believable depth reading {ascent.last_depth_m:.2f} m at t = {ascent.last_depth_t_s:.1f} s")
        lines.append(f"SURFACING NOT CONFIRMED: the float may not be at the surface ({where})")
    return lines


def reading_ages(tick: Tick, last_depth_s: float | None, last_piston_s: float | None) -> str:
    """The status line's note when readings are missing: the values shown are estimates."""
    notes = []
    if tick.depth_m is None:
        notes.append("depth" + (f" {tick.t_s - last_depth_s:.1f} s" if last_depth_s is not None else ""))
    if tick.piston_mm is None:
        notes.append("piston" + (f" {tick.t_s - last_piston_s:.1f} s" if last_piston_s is not None else ""))
    return ("ESTIMATES, no reading: " + ", ".join(notes)) if notes else ""
