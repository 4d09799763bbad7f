"""The distributions a plant spec may give instead of a number (profiler.tools.sweep.spec)."""
from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np
from pydantic import Field, model_validator

from common.params import Params

__all__ = ["DISTRIBUTIONS", "Choice", "Distribution", "LogUniform", "Normal", "Uniform"]


class _Interval(Params):
    """[low, high] with low not above high: the parameters of uniform and loguniform."""

    name: ClassVar[str]
    low: float
    high: float

    @model_validator(mode="after")
    def _ordered(self) -> "_Interval":
        if not self.low <= self.high:
            raise ValueError(f"{self.name}: low {self.low:g} must not be above high {self.high:g}")
        return self


class Uniform(_Interval):
    """`uniform: [low, high]`: every value in [low, high] equally likely."""

    name: ClassVar[str] = "uniform"
    low: float = Field(description="smallest value, in the key's unit")
    high: float = Field(description="largest value, in the key's unit; >= low")

    def draw(self, rng: np.random.Generator) -> float:
        return float(rng.uniform(self.low, self.high))

    def typical(self) -> float:
        return 0.5 * (self.low + self.high)


class LogUniform(_Interval):
    """`loguniform: [low, high]`: uniform in log(value); for scales (noise, gains)."""

    name: ClassVar[str] = "loguniform"
    low: float = Field(gt=0, description="smallest value, > 0, in the key's unit")
    high: float = Field(gt=0, description="largest value, in the key's unit; >= low")

    def draw(self, rng: np.random.Generator) -> float:
        return float(math.exp(rng.uniform(math.log(self.low), math.log(self.high))))

    def typical(self) -> float:
        return math.sqrt(self.low * self.high)


class Normal(Params):
    """`normal: {mean, std, min, max}`: Gaussian, truncated to [min, max] when given (drawn
    by the inverse CDF: one uniform number per draw, no rejection loop)."""

    name: ClassVar[str] = "normal"
    mean: float = Field(description="mean, in the key's unit")
    std: float = Field(ge=0, description="standard deviation, in the key's unit")
    min: float | None = Field(None, description="truncate below this (none: no bound)")
    max: float | None = Field(None, description="truncate above this (none: no bound)")

    @model_validator(mode="after")
    def _bounds(self) -> "Normal":
        lo = -math.inf if self.min is None else self.min
        hi = math.inf if self.max is None else self.max
        if not lo < hi:
            raise ValueError(f"normal: min {lo:g} must be below max {hi:g}")
        if self.std == 0 and not lo <= self.mean <= hi:
            raise ValueError(f"normal: std 0 and mean {self.mean:g} outside [min, max]")
        return self

    def draw(self, rng: np.random.Generator) -> float:
        from scipy.special import ndtr, ndtri

        u = float(rng.random())
        if self.std == 0:
            return float(self.mean)
        if self.min is None and self.max is None:
            return float(self.mean + self.std * ndtri(min(max(u, 1e-300), 1.0 - 2 ** -53)))
        lo = 0.0 if self.min is None else float(ndtr((self.min - self.mean) / self.std))
        hi = 1.0 if self.max is None else float(ndtr((self.max - self.mean) / self.std))
        if not hi > lo:  # a window in the far tail: the nearest bound
            return float(self.min if self.min is not None and self.mean < self.min else self.max)
        x = self.mean + self.std * float(ndtri(lo + (hi - lo) * u))
        if not math.isfinite(x):
            x = self.mean
        if self.min is not None:
            x = max(x, self.min)
        if self.max is not None:
            x = min(x, self.max)
        return float(x)

    def typical(self) -> float:
        x = self.mean
        if self.min is not None:
            x = max(x, self.min)
        if self.max is not None:
            x = min(x, self.max)
        return x


class Choice(Params):
    """`choice: [a, b, ...]`: one of the listed values, each equally likely."""

    name: ClassVar[str] = "choice"
    options: tuple[Any, ...] = Field(min_length=1, description="the values, any plant-file value")

    def draw(self, rng: np.random.Generator) -> Any:
        return self.options[int(rng.integers(len(self.options)))]

    def typical(self) -> Any:
        return self.options[0]


Distribution = Uniform | LogUniform | Normal | Choice
DISTRIBUTIONS: dict[str, type[Params]] = {d.name: d for d in (Uniform, LogUniform, Normal, Choice)}
