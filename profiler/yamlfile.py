"""YAML files with the place of every key and value, so each error names FILE:LINE:COLUMN.

Mappings become dicts, sequences become tuples (our parameter models are frozen), scalars
follow YAML 1.1's safe rules. Duplicate keys are errors, not a silent last-wins.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ValidationError

from hal.errors import InputError, Problem

Loc = tuple[Any, ...]
M = TypeVar("M", bound=BaseModel)


@dataclass(frozen=True)
class Document:
    """A parsed YAML file: its data, and the (line, column) (1-based) of each path in it.

    `keys` holds where a mapping key is written, `values` where a value starts.
    """

    file: str
    data: Any
    text: str
    keys: dict[Loc, tuple[int, int]] = field(default_factory=dict)
    values: dict[Loc, tuple[int, int]] = field(default_factory=dict)

    def place(self, loc: Loc) -> tuple[int | None, int | None]:
        """Line and column of `loc`, or of its nearest written ancestor."""
        loc = tuple(loc)
        while True:
            if loc in self.keys:
                return self.keys[loc]
            if loc in self.values:
                return self.values[loc]
            if not loc:
                return (None, None)
            loc = loc[:-1]

    def problem(self, loc: Loc, message: str) -> Problem:
        line, column = self.place(loc)
        return Problem(message, self.file, line, column)


def _mark(node: yaml.Node) -> tuple[int, int]:
    return (node.start_mark.line + 1, node.start_mark.column + 1)


def _construct(node: yaml.Node, loc: Loc, doc: Document, loader: yaml.SafeLoader,
               problems: list[Problem]) -> Any:
    doc.values[loc] = _mark(node)
    if isinstance(node, yaml.MappingNode):
        loader.flatten_mapping(node)  # merge keys (<<) as PyYAML does
        out: dict[Any, Any] = {}
        for key_node, value_node in node.value:
            key = loader.construct_object(key_node, deep=True)
            if not isinstance(key, (str, int, float, bool)) or key is None:
                problems.append(Problem(f"a key must be a plain scalar, not {key!r}", doc.file,
                                        *_mark(key_node)))
                continue
            if key in out:
                first = doc.keys[loc + (key,)]
                problems.append(Problem(f"duplicate key {key!r} (first at line {first[0]})",
                                        doc.file, *_mark(key_node)))
                continue
            doc.keys[loc + (key,)] = _mark(key_node)
            out[key] = _construct(value_node, loc + (key,), doc, loader, problems)
        return out
    if isinstance(node, yaml.SequenceNode):
        return tuple(_construct(item, loc + (i,), doc, loader, problems)
                     for i, item in enumerate(node.value))
    value = loader.construct_object(node, deep=True)
    if isinstance(value, float) and not math.isfinite(value):
        # YAML's .inf/.nan are legal YAML but never a legal physical value here.
        problems.append(Problem(f"{value!r} is not a finite number", doc.file, *_mark(node)))
    return value


def parse(text: str, file: str = "<string>") -> Document:
    """Parse YAML text; raise InputError with every problem's place."""
    doc = Document(file=file, data=None, text=text)
    problems: list[Problem] = []
    loader = None
    try:
        loader = yaml.SafeLoader(text)
        node = loader.get_single_node()
        data = {} if node is None else _construct(node, (), doc, loader, problems)
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        msg = " ".join(p for p in (e.context, e.problem) if p) or str(e)
        raise InputError(Problem(f"YAML syntax error: {msg}", file,
                                 mark.line + 1 if mark else None,
                                 mark.column + 1 if mark else None)) from None
    except yaml.reader.ReaderError as e:
        line = text.count("\n", 0, e.position) + 1
        column = e.position - (text.rfind("\n", 0, e.position) + 1) + 1
        raise InputError(Problem(f"YAML error: character {e.character!r} is not allowed in a YAML "
                                 "file", file, line, column)) from None
    except yaml.YAMLError as e:
        raise InputError(Problem(f"YAML error: {e}", file)) from None
    finally:
        if loader is not None:
            loader.dispose()
    if problems:
        raise InputError(problems)
    return Document(file=file, data=data, text=text, keys=doc.keys, values=doc.values)


def load(path: str | Path) -> Document:
    """Read and parse a YAML file; a missing or unreadable file is an InputError."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(Problem("no such file", str(path))) from None
    except IsADirectoryError:
        raise InputError(Problem("is a directory, not a file", str(path))) from None
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(Problem(f"cannot read: {e}", str(path))) from None
    return parse(text, str(path))


def _describe(err: dict[str, Any]) -> str:
    loc = err["loc"]
    name = ".".join(str(p) for p in loc if not isinstance(p, int)) or "file"
    kind = err["type"]
    value = err.get("input")
    if kind == "extra_forbidden":
        return f"unknown key {loc[-1]!r}"
    if kind == "missing":
        return f"missing key {loc[-1]!r}"
    msg = err["msg"]
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    if kind in ("value_error", "assertion_error"):
        return f"{name}: {msg}"
    shown = repr(value) if not isinstance(value, (dict, tuple, list)) else type(value).__name__
    return f"{name}: {msg[0].lower() + msg[1:]} (got {shown})"


def problems_from(error: ValidationError, doc: Document, prefix: Loc = ()) -> list[Problem]:
    """Map a pydantic error's locations (relative to `prefix` in the document) to places."""
    out = []
    for err in error.errors():
        # Unions add their tag as a path step ('function-after[...]'), a missing key has no
        # place of its own: keep only the steps written in the document.
        loc = prefix
        for step in err["loc"]:
            if (loc + (step,)) in doc.values or (loc + (step,)) in doc.keys:
                loc = loc + (step,)
        out.append(doc.problem(loc, _describe(err)))
    return out


def validate(model: type[M], doc: Document, data: Any = None, prefix: Loc = ()) -> M:
    """Validate `data` (default: the whole document) against `model`, errors with places."""
    try:
        return model.model_validate(doc.data if data is None else data)
    except ValidationError as e:
        raise InputError(problems_from(e, doc, prefix)) from None
