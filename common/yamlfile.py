"""YAML files with the place of every key and value, so each error names FILE:LINE:COLUMN.

Mappings become dicts, sequences become tuples (our parameter models are frozen), scalars
follow YAML 1.2's core schema (`1e-8` is a number, `yes` and `2024-01-01` are strings).
Duplicate keys are errors, not a silent last-wins. Nothing a file says can take much time or
memory: its size, its nesting and what its aliases expand to are bounded, tags other than
the core ones are refused, and messages quote at most a short prefix of a value.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ValidationError

from common.errors import InputError, Problem

__all__ = ["MAX_DEPTH", "MAX_FILE_BYTES", "MAX_INT_DIGITS", "MAX_NODES", "QUOTE_CHARS", "Document", "Loc",
           "load", "parse", "problems_from", "quote", "validate"]

Loc = tuple[Any, ...]
M = TypeVar("M", bound=BaseModel)

#: the largest file accepted, bytes: every file here is a few kB
MAX_FILE_BYTES = 1 << 20
#: the most values (scalars, mappings, sequences) a file may expand to, its aliases followed
MAX_NODES = 100_000
#: the deepest nesting of mappings and sequences, its aliases followed
MAX_DEPTH = 32
#: the longest prefix of a value quoted in a message, characters
QUOTE_CHARS = 60
#: the most digits in an integer (a bigger one is not a physical value, and slow to convert)
MAX_INT_DIGITS = 30

_TAG = "tag:yaml.org,2002:"
_SCALAR_TAGS = {_TAG + t for t in ("str", "int", "float", "bool", "null")}


def quote(value: Any) -> str:
    """repr(value), cut to a short prefix: a message never echoes a huge value."""
    text = repr(value)
    return text if len(text) <= QUOTE_CHARS else text[:QUOTE_CHARS] + f"... ({len(text)} characters)"


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader with YAML 1.2 core scalars and a bounded nesting depth while
    composing (PyYAML's composer recurses once per level)."""

    yaml_implicit_resolvers: dict = {}
    yaml_constructors = dict(yaml.SafeLoader.yaml_constructors)

    def __init__(self, stream: str):
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise yaml.composer.ComposerError(
                    None, None, f"nested more than {MAX_DEPTH} levels deep", self.peek_event().start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_yaml_int(self, node: yaml.ScalarNode) -> int:
        text = node.value.lstrip("+-")
        sign = -1 if node.value.startswith("-") else 1
        if text[:2] in ("0o", "0x"):
            digits, base = text[2:], 8 if text[1] == "o" else 16
        else:
            digits, base = text, 10
        if len(digits) > MAX_INT_DIGITS:
            raise yaml.constructor.ConstructorError(None, None, f"an integer of {len(digits)} digits is too "
                                                                "large", node.start_mark)
        return sign * int(digits, base)

    def construct_yaml_float(self, node: yaml.ScalarNode) -> float:
        text = node.value.lower()
        if text.lstrip("+-") == ".inf":
            return -math.inf if text.startswith("-") else math.inf
        if text == ".nan":
            return math.nan
        return float(text)


for _tag, _regexp, _first in (
        ("bool", r"^(?:true|True|TRUE|false|False|FALSE)$", "tTfF"),
        ("int", r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$", "-+0123456789"),
        ("float", r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
                  r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$", "-+0123456789."),
        ("null", r"^(?:~|null|Null|NULL|)$", ["~", "n", "N", ""])):
    _Loader.add_implicit_resolver(_TAG + _tag, re.compile(_regexp), list(_first))
_Loader.add_constructor(_TAG + "int", _Loader.construct_yaml_int)
_Loader.add_constructor(_TAG + "float", _Loader.construct_yaml_float)


def _screen(root: yaml.Node, file: str) -> None:
    """Refuse, before anything is built, a node graph that contains itself, nests deeper
    than MAX_DEPTH, expands to more than MAX_NODES values, or carries a non-core tag."""
    sizes: dict[int, int] = {}
    depths: dict[int, int] = {}
    active: set[int] = set()

    def fail(node: yaml.Node, message: str) -> InputError:
        return InputError(Problem(message, file, *_mark(node)))

    def visit(node: yaml.Node, level: int) -> tuple[int, int]:
        key = id(node)
        if key in sizes:
            if level + depths[key] > MAX_DEPTH:
                raise fail(node, f"nested more than {MAX_DEPTH} levels deep (through aliases)")
            return sizes[key], depths[key]
        if key in active:
            raise fail(node, "an alias refers to a node that contains itself")
        if isinstance(node, yaml.ScalarNode):
            if node.tag not in _SCALAR_TAGS:
                raise fail(node, f"the tag {quote(node.tag)} is not allowed (only plain values)")
            sizes[key], depths[key] = 1, 0
            return 1, 0
        want = _TAG + ("map" if isinstance(node, yaml.MappingNode) else "seq")
        if node.tag != want:
            raise fail(node, f"the tag {quote(node.tag)} is not allowed (only plain mappings and sequences)")
        if level >= MAX_DEPTH:
            raise fail(node, f"nested more than {MAX_DEPTH} levels deep (through aliases)")
        active.add(key)
        children = ([n for pair in node.value for n in pair] if isinstance(node, yaml.MappingNode)
                    else list(node.value))
        size, depth = 1, 0
        for child in children:
            n, d = visit(child, level + 1)
            size += n
            depth = max(depth, d + 1)
            if size > MAX_NODES:
                raise fail(node, f"expands to more than {MAX_NODES} values: too many aliases")
        active.discard(key)
        sizes[key], depths[key] = size, depth
        return size, depth

    visit(root, 0)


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
            key = loader.construct_object(key_node, deep=True) if isinstance(key_node, yaml.ScalarNode) else None
            if not isinstance(key, (str, int, float, bool)) or key is None:
                what = quote(key) if isinstance(key_node, yaml.ScalarNode) else "a mapping or a sequence"
                problems.append(Problem(f"a key must be a plain scalar, not {what}", doc.file,
                                        *_mark(key_node)))
                continue
            if key in out:
                first = doc.keys[loc + (key,)]
                problems.append(Problem(f"duplicate key {quote(key)} (first at line {first[0]})",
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
        problems.append(Problem(f"{quote(value)} is not a finite number", doc.file, *_mark(node)))
    return value


def parse(text: str, file: str = "<string>") -> Document:
    """Parse YAML text; raise InputError with every problem's place."""
    if len(text) > MAX_FILE_BYTES:
        raise InputError(Problem(f"{len(text)} characters: more than the {MAX_FILE_BYTES} bytes a file "
                                 "may have", file))
    doc = Document(file=file, data=None, text=text)
    problems: list[Problem] = []
    loader = None
    try:
        loader = _Loader(text)
        node = loader.get_single_node()
        if node is not None:
            _screen(node, file)
        data = {} if node is None else _construct(node, (), doc, loader, problems)
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        msg = " ".join(p for p in (e.context, e.problem) if p) or str(e)
        if len(msg) > 4 * QUOTE_CHARS:
            msg = msg[:4 * QUOTE_CHARS] + "..."
        raise InputError(Problem(f"YAML syntax error: {msg}", file,
                                 mark.line + 1 if mark else None,
                                 mark.column + 1 if mark else None)) from None
    except yaml.reader.ReaderError as e:
        line = text.count("\n", 0, e.position) + 1
        column = e.position - (text.rfind("\n", 0, e.position) + 1) + 1
        raise InputError(Problem(f"YAML error: character {e.character!r} is not allowed in a YAML "
                                 "file", file, line, column)) from None
    except yaml.YAMLError as e:
        raise InputError(Problem(f"YAML error: {str(e)[:4 * QUOTE_CHARS]}", file)) from None
    except RecursionError:  # a last guard: the limits above keep the recursion shallow
        raise InputError(Problem("nested too deeply", file)) from None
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
        with open(path, "rb") as f:
            # never more than the limit: a device such as /dev/zero has no end
            raw = f.read(MAX_FILE_BYTES + 1)
        if len(raw) > MAX_FILE_BYTES:
            raise InputError(Problem(f"more than the {MAX_FILE_BYTES} bytes a file may have", str(path)))
        text = raw.decode("utf-8")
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
        return f"unknown key {quote(loc[-1])}"
    if kind == "missing":
        return f"missing key {quote(loc[-1])}"
    msg = err["msg"]
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    if kind in ("value_error", "assertion_error"):
        return f"{name}: {msg}"
    shown = quote(value) if not isinstance(value, (dict, tuple, list)) else type(value).__name__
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
