"""The boundary to hardware: Sample and Truth types, the Hal protocol, shared parameters and
the project's exceptions. Imports nothing of ours."""
from hal.errors import FrameError, HalError, InputError, LinkError, LinkLost, Problem, ProfilerError
from hal.params import ActuatorParams, BodyParams, Params, SensorParams
from hal.types import Hal, LinkStatus, Sample, Timed, Truth

__all__ = ["ActuatorParams", "BodyParams", "FrameError", "Hal", "HalError", "InputError", "LinkError",
           "LinkLost", "LinkStatus", "Params", "Problem", "ProfilerError", "Sample", "SensorParams",
           "Timed", "Truth"]
