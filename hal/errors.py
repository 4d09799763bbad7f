"""The boundary's exceptions: a link that cannot be opened or is lost, a frame that is not valid.
They derive from the project's root error (common.errors.ProfilerError)."""
from __future__ import annotations

from common.errors import ProfilerError

__all__ = ["FrameError", "HalError", "LinkError", "LinkLost"]


class HalError(ProfilerError):
    """The hardware boundary failed: a link that cannot be opened or is lost."""


class FrameError(HalError):
    """A frame on the serial link that is not valid: reason is one of cobs, short, crc,
    version, type, length, overlong. Decoders count these; they never reach the brain."""

    def __init__(self, reason: str, payload: bytes = b"", detail: str = ""):
        self.reason = reason
        self.payload = payload
        self.detail = detail
        super().__init__(f"bad frame ({reason}{': ' + detail if detail else ''})")


class LinkError(HalError):
    """The serial link to the Arduino cannot be opened or set up: nothing was started."""

    def __init__(self, port: str, message: str):
        self.port = port
        super().__init__(f"{port}: {message}")


class LinkLost(LinkError):
    """The link went away mid-run and did not come back within reconnect_timeout_s. The
    firmware's own watchdog drives the float to full buoyancy; surfacing is not confirmed."""

    def __init__(self, port: str, message: str, silent_s: float):
        self.silent_s = silent_s
        super().__init__(port, message)
