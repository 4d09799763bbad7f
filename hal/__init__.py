"""The boundary to hardware: the Sample and Truth records, the Hal protocol, the boundary's
errors, the wire protocol (wire) and the serial driver (serial_hal). Imports nothing of ours
but common; the shared errors and parameters it exports are common's (compatibility)."""
from hal.errors import FrameError, HalError, InputError, LinkError, LinkLost, Problem, ProfilerError
from hal.params import ActuatorParams, BodyParams, Params, SensorParams
from hal.types import Hal, LinkStatus, Sample, Timed, Truth

__all__ = ["ActuatorParams", "BodyParams", "FrameError", "Hal", "HalError", "InputError", "LinkError",
           "LinkLost", "LinkStatus", "Params", "Problem", "ProfilerError", "Sample", "SensorParams",
           "Timed", "Truth"]
