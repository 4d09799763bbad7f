"""Compatibility: YAML files with places are common.yamlfile (sim reads its plant files with
it too); imported from here by the code written before it moved."""
from common.yamlfile import (
    MAX_DEPTH,
    MAX_FILE_BYTES,
    MAX_INT_DIGITS,
    MAX_NODES,
    QUOTE_CHARS,
    Document,
    Loc,
    load,
    parse,
    problems_from,
    quote,
    validate,
)

__all__ = ["MAX_DEPTH", "MAX_FILE_BYTES", "MAX_INT_DIGITS", "MAX_NODES", "QUOTE_CHARS", "Document", "Loc",
           "load", "parse", "problems_from", "quote", "validate"]
