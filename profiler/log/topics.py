"""The log's topics: their names, their records' field tables and the JSON schemas built
from them. What a log is made of, independent of how it is written or read.

- `/float/state`  every tick: what the brain measured, believed and commanded
- `/sim/truth`    every tick in simulation: what the simulated plant really did
- `/mission/event` each transition or fault
- `/float/timing` every tick of a real-time run (`profiler run`): the loop's latency and jitter
- `/float/link`   a serial run: the link's counters, once a second and when one changes

A float that is NaN or infinite is written as null, so every message is valid JSON. The
schemas mark the fields that are null by contract (a missing reading, no target); a null
anywhere else means a non-finite value was logged, which checkers are meant to flag.
"""
from __future__ import annotations

import json
from typing import NamedTuple

FLOAT_STATE = "/float/state"
SIM_TRUTH = "/sim/truth"
MISSION_EVENT = "/mission/event"
FLOAT_TIMING = "/float/timing"   # real-time runs only (profiler run): the loop's timing
FLOAT_LINK = "/float/link"       # serial runs only: the link's counters, once a second and on change


class Field(NamedTuple):
    """One field of a record: the log's JSON key, and the record's attribute of that name."""

    name: str
    kind: str         # number | segment (a segment index, an integer) | string | bool | object
    unit: str         # "" when it has none (a count, a flag, a text)
    nullable: bool    # null by contract (a missing reading, no target); else null only if non-finite
    description: str
    exact: bool = False  # a replay input: always written so that it round-trips
    source: str = ""     # the record's attribute it is written from, when not `name`


#: the JSON schema type of each kind
JSON_TYPES = {"number": "number", "segment": "integer", "string": "string", "bool": "boolean",
              "object": "object"}

def json_type(f: Field) -> str | list[str]:
    """The field's JSON schema type: its kind's, or [that, "null"] when it is nullable."""
    return [JSON_TYPES[f.kind], "null"] if f.nullable else JSON_TYPES[f.kind]


T_S = Field("t_s", "number", "s", False, "HAL sample time since the first sample, s", exact=True)

# Order is JSON order: exact numbers, other numbers, then the rest (the writer's templates
# depend on it).
STATE_FIELDS = (
    T_S,
    Field("depth_m", "number", "m", True, "measured depth (positive down), m; null when missing or "
           "invalid", exact=True),
    Field("piston_mm", "number", "mm", True, "measured piston position, mm; null when missing or invalid",
           exact=True),
    Field("depth_est_m", "number", "m", True, "estimated depth, m; null until the first valid depth reading"),
    Field("velocity_est_m_s", "number", "m/s", True,
          "estimated vertical velocity (positive down), m/s; null until the first valid depth reading"),
    Field("piston_est_mm", "number", "mm", True, "estimated piston position, mm; null until the first valid "
          "piston reading"),
    Field("piston_ref_mm", "number", "mm", False, "piston position the depth controller asks for, mm"),
    Field("voltage_v", "number", "V", False, "voltage commanded to the piston motor, V"),
    Field("target_depth_m", "number", "m", True, "the segment's goal depth, m; null when none"),
    Field("reference_depth_m", "number", "m", True,
           "the moving reference depth the controller tracks, m; null when none"),
    Field("integrator_mm", "number", "mm", False, "depth controller integrator (neutral piston estimate), mm"),
    Field("p_mm", "number", "mm", False, "depth controller proportional term, mm"),
    Field("i_mm", "number", "mm", False, "depth controller integral term, mm",
          source="integrator_mm"),  # the integrator is the integral term
    Field("d_mm", "number", "mm", False, "depth controller derivative term, mm"),
    Field("state", "string", "", False, "executive state"),
    Field("segment", "segment", "", True, "index of the mission segment (0-based); null when none"),
    Field("saturated", "bool", "", False, "the controller output was clipped to its limits"),
)
TRUTH_FIELDS = (
    T_S,
    Field("depth_m", "number", "m", False, "true depth (positive down), m"),
    Field("velocity_m_s", "number", "m/s", False, "true vertical velocity (positive down), m/s"),
    Field("piston_mm", "number", "mm", False, "true piston position, mm"),
    Field("neutral_piston_mm", "number", "mm", False,
           "piston position of neutral buoyancy at the true depth (drift and leak included), mm"),
)
TIMING_FIELDS = (
    T_S,
    Field("period_s", "number", "s", True, "host time between this sample and the previous one, s"),
    Field("jitter_s", "number", "s", True, "period_s minus the sample period, s"),
    Field("compute_s", "number", "s", False, "host time from read() returning to command() returning, s"),
    Field("latency_s", "number", "s", False, "host time from the sample's arrival to its command leaving, s"),
    Field("missed", "bool", "", False, "latency_s was over the deadline (one sample period)"),
    Field("missing", "bool", "", False, "the sample did not arrive in its period"),
)
LINK_FIELDS = (
    T_S,
    Field("frames_ok", "number", "", False, "valid frames received (telemetry and info)"),
    Field("frames_bad", "number", "", False, "corrupted frames received (CRC, COBS, length, version)"),
    Field("frames_lost", "number", "", False, "frames the board sent that never arrived intact (sequence gaps)"),
    Field("frames_late", "number", "", False, "telemetry that came after its sample was declared missing"),
    Field("samples_missing", "number", "", False, "samples returned as missing"),
    Field("remote_bad", "number", "", False, "bad frames the board received"),
    Field("remote_ok", "number", "", False, "valid frames the board received"),
    Field("commands_sent", "number", "", False, "MOTOR frames written"),
    Field("write_errors", "number", "", False, "writes that failed or timed out"),
    Field("device_resets", "number", "", False, "firmware restarts seen"),
    Field("reconnects", "number", "", False, "times the port was opened again"),
    Field("watchdog_trips", "number", "", False, "times the firmware's watchdog took over"),
    Field("device_status", "number", "", False, "status flags of the last telemetry (docs/protocol.md)"),
    Field("loop_latency_s", "number", "s", True,
           "board-measured: telemetry sent to the command answering it received, s; null unknown"),
    Field("temperature_c", "number", "degC", True, "pressure sensor temperature, degC; null unknown"),
    Field("frames_rejected", "number", "", False,
          "valid frames dropped: duplicates, stale or replayed, the host's own types"),
    Field("clock_jumps", "number", "", False, "telemetry whose clock leapt ahead of the host's (a fault)"),
    Field("connected", "bool", "", False, "the port is open"),
    Field("failsafe", "bool", "", False, "the firmware's watchdog has the motor"),
)
EVENT_FIELDS = (
    T_S,
    Field("kind", "string", "", False, "what happened (transition, fault, abort, ...)"),
    Field("from_state", "string", "", False, "executive state before the event"),
    Field("to_state", "string", "", False, "executive state after the event"),
    Field("reason", "string", "", False, "why, in words"),
    Field("segment", "segment", "", True, "index of the mission segment (0-based); null when none"),
    # the description is the logs' schema, which names the trials' module as it was when the
    # field was added (now profiler.brain.experiment): a schema changes only with a reason
    Field("trial", "object", "", True,
          "an identification trial's parameters by name, each with its unit in its name "
          "(profiler.experiment): on trial_start the trial's `number` and settings, on trial_end "
          "its `number` and `outcome`; null on every other event"),
)


def schema(title: str, description: str, fields: tuple[Field, ...]) -> bytes:
    """The JSON schema (jsonschema) of a record with these fields, as the log stores it."""
    doc = {"title": title, "description": description, "type": "object",
           "properties": {f.name: {"type": json_type(f), "description": f.description}
                          for f in fields},
           "required": [f.name for f in fields]}
    return json.dumps(doc, indent=1).encode()


class TopicSpec(NamedTuple):
    """One topic: its name, its schema's name and description, its records' fields."""

    topic: str
    title: str
    description: str
    fields: tuple[Field, ...]


STATE = TopicSpec(FLOAT_STATE, "profiler.FloatState", "One tick of the float's brain.",
                  STATE_FIELDS)
TRUTH = TopicSpec(SIM_TRUTH, "profiler.SimTruth",
                  "The simulated plant's true state, same instant as /float/state.", TRUTH_FIELDS)
EVENT = TopicSpec(MISSION_EVENT, "profiler.MissionEvent", "A state transition or fault.",
                  EVENT_FIELDS)
TIMING = TopicSpec(FLOAT_TIMING, "profiler.LoopTiming",
                   "Real-time timing of one tick, on the host's monotonic clock.", TIMING_FIELDS)
LINK = TopicSpec(FLOAT_LINK, "profiler.LinkStatus",
                 "The serial link's counters (hal.types.LinkStatus).", LINK_FIELDS)
#: every topic of ours, in the order a reader checks them
TOPICS = (STATE, TRUTH, EVENT, TIMING, LINK)

#: the fields each record of our topics must have (the rest are checked when present):
#: what the contract names, so that logs written before a field was added still read
REQUIRED = {
    FLOAT_STATE: {"t_s", "depth_m", "depth_est_m", "velocity_est_m_s", "piston_mm", "piston_est_mm",
                  "piston_ref_mm", "voltage_v", "target_depth_m", "reference_depth_m", "integrator_mm",
                  "state", "segment"},
    SIM_TRUTH: {"t_s", "depth_m", "velocity_m_s", "piston_mm", "neutral_piston_mm"},
    MISSION_EVENT: {"t_s", "kind"},
    FLOAT_TIMING: {"t_s"},
    FLOAT_LINK: {"t_s"},
}
