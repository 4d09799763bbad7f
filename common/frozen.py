"""`quick_make`: a fast factory for a frozen dataclass with slots, for the records built every
tick (the brain's tick, the simulator's truth, the executive's input).

A frozen dataclass's own `__init__` stores each field through `object.__setattr__` (its
`__setattr__` refuses), a call per field: for the 18 fields of a tick about 2 µs, a third of
the brain's whole tick. `Cls.make(...)`, which `quick_make` adds, takes the same arguments
as `Cls(...)` and builds the same object about ten times faster: it fills an instance of a
mutable twin of the class (the same fields, the same slots, so the same memory layout) with
plain attribute stores, then makes it an instance of the frozen class by assigning its
`__class__`, which Python allows between classes of the same layout. What comes out is a
`Cls` in every respect (type, fields, defaults, repr, equality, hash, pickling are the
dataclass's own) and frozen like any other.
"""
from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

__all__ = ["quick_make"]

T = TypeVar("T")


def quick_make(cls: type[T]) -> type[T]:
    """Give `cls`, a `@dataclass(frozen=True, slots=True)` deriving from nothing but object,
    a static method `make` with the signature of its `__init__`; apply it above the
    dataclass decorator. Fields may have plain defaults, not default factories, and the
    class no `__post_init__`."""
    params = dataclasses.fields(cls)  # type: ignore[arg-type]
    if (not getattr(cls, "__slots__", None) or not cls.__dataclass_params__.frozen  # type: ignore[attr-defined]
            or cls.__bases__ != (object,)):
        raise TypeError(f"{cls.__name__}: quick_make is for frozen dataclasses with slots, on object")
    if hasattr(cls, "__post_init__"):
        raise TypeError(f"{cls.__name__}: quick_make does not call __post_init__")
    twin = dataclasses.dataclass(slots=True)(type(
        f"_{cls.__name__}Twin", (), {"__annotations__": {f.name: Any for f in params},
                                     "__module__": cls.__module__}))
    if twin.__slots__ != cls.__slots__:  # type: ignore[attr-defined]
        raise AssertionError(f"{cls.__name__}: the twin's slots differ")
    env: dict[str, object] = {"_new": object.__new__, "_twin": twin, "_cls": cls}
    signature, body = [], []
    for i, f in enumerate(params):
        if f.default_factory is not dataclasses.MISSING:
            raise TypeError(f"{cls.__name__}.{f.name}: quick_make takes no default factory")
        if f.default is dataclasses.MISSING:
            signature.append(f.name)
        else:
            env[f"_default{i}"] = f.default
            signature.append(f"{f.name}=_default{i}")
        body.append(f"    o.{f.name} = {f.name}")
    source = (f"def make({', '.join(signature)}):\n    o = _new(_twin)\n" + "\n".join(body)
              + "\n    o.__class__ = _cls\n    return o\n")
    exec(source, env)  # noqa: S102 - our own text, built from the dataclass's field names
    make = env["make"]
    make.__qualname__ = f"{cls.__qualname__}.make"  # type: ignore[attr-defined]
    make.__module__ = cls.__module__
    make.__doc__ = f"A {cls.__name__}, as {cls.__name__}(...) makes it, faster (common.frozen)."
    cls.make = staticmethod(make)  # type: ignore[attr-defined]
    return cls
