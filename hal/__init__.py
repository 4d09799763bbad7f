"""The boundary to hardware: Sample and Truth types, the Hal protocol, shared parameters and
the project's exceptions. Imports nothing of ours."""
from hal.errors import HalError, InputError, Problem, ProfilerError
from hal.params import ActuatorParams, BodyParams, Params, SensorParams
from hal.types import Hal, Sample, Truth

__all__ = ["ActuatorParams", "BodyParams", "Hal", "HalError", "InputError", "Params", "Problem",
           "ProfilerError", "Sample", "SensorParams", "Truth"]
