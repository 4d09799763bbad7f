"""`by_name`: a named tuple that is read by name only, for the records made every tick.

The records that cross modules every tick (the brain's tick, the executive's input, the
simulator's truth) are named tuples made with `hal.types.make_record`, one C call; a frozen
dataclass costs several times as much to make (its constructor stores each field through a
call, and a faster one still stores them one by one), and a simulated tick does little else
(docs/speed.md). What the frozen dataclass would give besides immutability, that a record is
read by name and never by position, `by_name` gives the named tuple: indexing, slicing,
iterating and unpacking it raise TypeError, so `tick[:17]` or `t, depth, *rest = truth` cannot
creep back. Attributes, equality, hashing, repr and pickling work as for any named tuple.
"""
from __future__ import annotations

from typing import Any, NoReturn, TypeVar

__all__ = ["by_name"]

T = TypeVar("T")


def by_name(cls: type[T]) -> type[T]:
    """Make `cls`, a typing.NamedTuple, readable by name only (see the module's text)."""
    if not (issubclass(cls, tuple) and hasattr(cls, "_fields")):
        raise TypeError(f"{cls.__name__}: by_name is for named tuples")
    name = cls.__name__

    def refuse(self: Any, *_: Any) -> NoReturn:
        raise TypeError(f"a {name} is read by name (its fields: {', '.join(cls._fields)}), "  # type: ignore[attr-defined]
                        "not by position")

    def reduce(self: Any) -> tuple:
        return tuple.__new__, (cls, tuple.__getitem__(self, slice(None)))

    cls.__getitem__ = refuse  # type: ignore[assignment,method-assign]
    cls.__iter__ = refuse  # type: ignore[assignment,method-assign]
    cls.__reduce__ = reduce  # type: ignore[assignment,method-assign]
    return cls
