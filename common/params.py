"""The base of every file model: frozen, strict, no unknown keys, no NaN or infinity, no
absurd magnitude."""
from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, ValidationInfo, field_validator

__all__ = ["MAX_MAGNITUDE", "MIN_MAGNITUDE", "Params"]

#: no number in a file of ours is larger than this in magnitude (a depth in m, a time in s)...
MAX_MAGNITUDE = 1e9
#: ... or smaller, other than 0 (a noise density, a gain)
MIN_MAGNITUDE = 1e-12


def _check_magnitude(value: Any) -> None:
    if isinstance(value, bool):
        return
    if isinstance(value, (int, float)):
        if abs(value) > MAX_MAGNITUDE:
            raise ValueError(f"{value:.3g} is beyond the ±{MAX_MAGNITUDE:g} any value here may have")
        if isinstance(value, float) and value != 0.0 and abs(value) < MIN_MAGNITUDE:
            raise ValueError(f"{value:.3g} is not 0 but smaller than {MIN_MAGNITUDE:g}: not a physical value")
    elif isinstance(value, tuple):
        for item in value:
            _check_magnitude(item)


class Params(BaseModel):
    """Frozen, strict, no unknown keys, no NaN or infinity, no absurd magnitude: the base of
    every file model. Each field also has the bounds of what is physically meaningful."""

    model_config = ConfigDict(strict=True, extra="forbid", frozen=True, allow_inf_nan=False)

    @field_validator("*", mode="after")
    @classmethod
    def _bounded(cls, value: Any, info: ValidationInfo) -> Any:
        _check_magnitude(value)
        return value
