"""The boundary to hardware: the Sample and Truth records, the Hal protocol, the boundary's
errors, the wire protocol (wire) and the serial driver (serial_hal). Imports nothing of ours
but common (the project's errors and file models are common's: import them from there)."""
from hal.errors import FrameError, HalError, LinkError, LinkLost
from hal.types import Hal, LinkStatus, Sample, Timed, Truth

__all__ = ["FrameError", "Hal", "HalError", "LinkError", "LinkLost", "LinkStatus", "Sample", "Timed", "Truth"]
