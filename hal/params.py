"""Compatibility: the file models' base is common.params, the float's hardware parameters
common.model_params; imported from here by the code written before they moved."""
from common.model_params import ActuatorParams, BodyParams, SensorParams
from common.params import MAX_MAGNITUDE, MIN_MAGNITUDE, Params

__all__ = ["MAX_MAGNITUDE", "MIN_MAGNITUDE", "ActuatorParams", "BodyParams", "Params", "SensorParams"]
