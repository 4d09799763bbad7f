"""The plant file: the simulated truth (`--plant PLANT.yaml`, docs/model.md), and the one
function that reads it (`load_plant`), for the command line and the stand-in boards alike.

Which model flies it is sim.plant's `make_plant`: the identified model (eq. 9, 10) or the
physical one (eq. 3, 4; sim.physical).
"""
from __future__ import annotations

from typing import Literal

from pydantic import Field, ValidationInfo, field_validator

from common import yamlfile
from common.model_params import ActuatorParams, BodyParams, SensorParams
from common.params import Params
from sim.faults import AnyFault
from sim.physical_params import PhysicalParams

__all__ = ["InitialParams", "PlantConfig", "WaterParams", "load_plant"]


class WaterParams(Params):
    """The water column."""

    bottom_m: float = Field(
        5.0, gt=0, le=11000, description="depth of the bottom, m (§2: 5 m test pool); the float rests on it")


class InitialParams(Params):
    """The float at t = 0, at rest (v = 0, w = 0)."""

    depth_m: float = Field(0.0, ge=0, description="initial depth, m, within [0, water.bottom_m]")
    piston_mm: float = Field(0.0, description="initial piston position, mm, within actuator.travel_mm")


class PlantConfig(Params):
    """The plant file: the simulated truth (docs/model.md). Defaults are the paper's identified
    float (eq. 9, 10), neutral at the centre, in the 5 m pool, starting at rest at the surface."""

    model: Literal["identified", "physical"] = Field(
        "identified", description="plant model: identified (eq. 9-10) or physical (eq. 3-4, "
                                  "parameters under `physical`)")
    physical: PhysicalParams = Field(
        default_factory=PhysicalParams,
        description="eq. 3, 4 in SI, model physical only; defaults reproduce eq. 9, 10")
    actuator: ActuatorParams = Field(
        default_factory=ActuatorParams,
        description="eq. 9; with model physical only max_voltage_v and travel_mm apply")
    body: BodyParams = Field(default_factory=BodyParams, description="eq. 10, model identified only")
    neutral_offset_mm: float = Field(
        0.0, ge=-500, le=500, description="true x_n at the surface, mm (the paper assumes 0)")
    neutral_drift_mm_per_m: float = Field(
        0.0, ge=-100, le=100,
        description="d in x_n(z) = neutral_offset_mm + d z, mm/m (hull deformation, §1; 0 in eq. 10)")
    sensors: SensorParams = Field(default_factory=SensorParams, description="§2, §4.2")
    drop_weight_mm: float = Field(
        30.0, ge=0, le=500, description="the drop weight's buoyancy as piston travel, mm: released, x_n moves in "
                                "by this much; 30 mm (about 420 g at 14 cm³/mm) is more than the half travel, "
                                "so the float rises with the piston stuck fully in")
    water: WaterParams = Field(default_factory=WaterParams, description="the water column")
    initial: InitialParams = Field(default_factory=InitialParams, validate_default=True,
                                   description="state at t = 0")
    faults: tuple[AnyFault, ...] = Field((), description="injected faults (docs/faults.md), none by default")

    @field_validator("model", mode="before")
    @classmethod
    def _known_model(cls, value: object) -> object:
        if isinstance(value, str) and value not in ("identified", "physical"):
            raise ValueError(f"unknown model {value!r:.60}; the known models are 'identified' "
                             "(eq. 9-10) and 'physical' (eq. 3-4)")
        return value

    # The other model's parameters would be silently ignored: refuse them, at their place.
    # (info.data holds the fields declared before, so `model` is known here.)
    @field_validator("physical")
    @classmethod
    def _physical_only_for_physical(cls, physical: PhysicalParams, info: ValidationInfo) -> PhysicalParams:
        if info.data.get("model") == "identified":
            raise ValueError("physical parameters apply to model 'physical' only "
                             "(this plant file has model 'identified')")
        return physical

    @field_validator("actuator")
    @classmethod
    def _actuator_limits_only_for_physical(cls, actuator: ActuatorParams,
                                           info: ValidationInfo) -> ActuatorParams:
        if info.data.get("model") == "physical":
            unused = sorted({"gain_mm_per_s_per_v", "time_constant_s"} & actuator.model_fields_set)
            if unused:
                raise ValueError(f"{', '.join(unused)}: eq. 9 parameters, not used by model "
                                 "'physical' (set physical.* instead)")
        return actuator

    @field_validator("body")
    @classmethod
    def _body_only_for_identified(cls, body: BodyParams, info: ValidationInfo) -> BodyParams:
        if info.data.get("model") == "physical":
            raise ValueError("eq. 10 parameters, not used by model 'physical' "
                             "(set physical.float_mass_kg, drag_coefficient_kg_per_m, ... instead)")
        return body

    @field_validator("initial")
    @classmethod
    def _initial_inside(cls, initial: InitialParams, info: ValidationInfo) -> InitialParams:
        # info.data holds only the fields that validated, so a bad water or actuator key
        # reports its own error instead of a confusing one here.
        water = info.data.get("water")
        if water is not None and initial.depth_m > water.bottom_m:
            raise ValueError(f"initial depth_m {initial.depth_m} m is below the bottom "
                             f"(water.bottom_m {water.bottom_m} m)")
        actuator = info.data.get("actuator")
        if actuator is not None:
            lo_mm, hi_mm = actuator.travel_mm
            if not lo_mm <= initial.piston_mm <= hi_mm:
                raise ValueError(f"initial piston_mm {initial.piston_mm} mm is outside "
                                 f"actuator.travel_mm [{lo_mm}, {hi_mm}]")
        return initial


def load_plant(path: str | None) -> tuple[PlantConfig, str]:
    """The plant of a plant file and the file's text, or the default plant and "" when there
    is no file; InputError, at the file's FILE:LINE:COLUMN, when it is not a valid plant."""
    if not path:
        return PlantConfig(), ""
    doc = yamlfile.load(path)
    return yamlfile.validate(PlantConfig, doc, {} if doc.data is None else doc.data), doc.text
