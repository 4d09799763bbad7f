"""The simulated float's state, its contact modes and the interface every plant model offers
(the identified model of sim.plant, the physical one of sim.physical)."""
from __future__ import annotations

from typing import Literal, NamedTuple, Protocol

PISTON_FREE = "free"
PISTON_LOW = "low"          # at the low end stop: x = travel low, v = 0
PISTON_HIGH = "high"        # at the high end stop: x = travel high, v = 0
PISTON_STALLED = "stalled"  # piston_stall fault: x held, v = 0, whatever the voltage
PISTON_HELD = "held"        # physical plant, self-locking spindle: the load cannot back-drive it
BODY_FREE = "free"
BODY_SURFACE = "surface"    # resting at the surface: z = 0, w = 0
BODY_BOTTOM = "bottom"      # resting on the bottom: z = bottom_m, w = 0

PistonMode = Literal["free", "low", "high", "stalled", "held"]
BodyMode = Literal["free", "surface", "bottom"]


class PlantState(NamedTuple):
    """The simulated float at time t_s (s). modes = (piston mode, body mode)."""

    t_s: float
    piston_velocity_mm_s: float
    piston_mm: float
    velocity_m_s: float
    depth_m: float
    leak_offset_mm: float
    modes: tuple[PistonMode, BodyMode]


class Plant(Protocol):
    """What SimHal needs of a plant model: pure steps from a state."""

    def initial_state(self) -> PlantState: ...

    def step(self, state: PlantState, voltage_v: float, dt_s: float,
             t_s: float | None = None) -> PlantState: ...

    def neutral_piston_mm(self, state: PlantState) -> float: ...
