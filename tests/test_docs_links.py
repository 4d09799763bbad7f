"""No citation of a file the repository lacks: every Markdown file that the code, the tests,
the benchmarks or the docs cite exists (and so does the heading a `#anchor` names), and
nothing cites the design notes outside the repository: docs/ is the reference."""
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCANNED = ("profiler", "hal", "sim", "tests", "benchmarks", "docs", "firmware", "missions", "floats",
           "plants", "sweeps", "foxglove")
TEXT_SUFFIXES = {".py", ".md", ".yaml", ".yml", ".toml", ".json", ".c", ".h", ".ino", ".txt", ".cfg"}
SKIPPED_PARTS = {"__pycache__", "build", ".pytest_cache", ".hypothesis"}

# Files that still cite the outside design notes, waiting for their owners to cite docs/
# instead (the replacement for each line is listed where the change was handed over). Empty
# this set as they are fixed: the test fails on an entry that no longer cites them.
KNOWN_REMAINDER: set[str] = set()

_OUTSIDE_NOTES = re.compile(r"\bDESIGN(?:\.md)?\b")
_MD_CITATION = re.compile(r"(?<![\w./-])((?:\.{1,2}/)?[\w./-]*\w\.md)(?:#([\w-]+))?")


def _files() -> list[Path]:
    out = [ROOT / "README.md", ROOT / "pyproject.toml"]
    for top in SCANNED:
        for p in sorted((ROOT / top).rglob("*")):
            if p.is_file() and (p.suffix in TEXT_SUFFIXES or p.name == "Makefile") \
                    and not SKIPPED_PARTS & set(p.relative_to(ROOT).parts):
                out.append(p)
    return out


def _slug(heading: str) -> str:
    """GitHub's anchor for a Markdown heading."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def _anchors(md: Path) -> set[str]:
    return {_slug(line.lstrip("#")) for line in md.read_text().splitlines() if line.startswith("#")}


def _target(cited: str, source: Path) -> Path | None:
    """The cited file: relative to the repository, else to the citing file's folder."""
    for base in (ROOT, source.parent):
        candidate = (base / cited).resolve()
        if candidate.is_file() and ROOT in candidate.parents:
            return candidate
    return None


def test_every_cited_markdown_file_exists():
    missing = []
    for f in _files():
        for n, line in enumerate(f.read_text(errors="replace").splitlines(), 1):
            for m in _MD_CITATION.finditer(line):
                cited, anchor = m.group(1), m.group(2)
                if _OUTSIDE_NOTES.search(cited):
                    continue  # the next test's
                target = _target(cited, f)
                where = f"{f.relative_to(ROOT)}:{n}"
                if target is None:
                    missing.append(f"{where}: {cited}: no such file in the repository")
                elif anchor and anchor not in _anchors(target):
                    missing.append(f"{where}: {cited}#{anchor}: no such heading in {target.relative_to(ROOT)}")
    assert not missing, "\n".join(missing)


def test_nothing_cites_the_design_notes_outside_the_repository():
    citing = {}
    for f in _files():
        if f == Path(__file__).resolve():
            continue
        lines = [n for n, line in enumerate(f.read_text(errors="replace").splitlines(), 1)
                 if _OUTSIDE_NOTES.search(line)]
        if lines:
            citing[str(f.relative_to(ROOT))] = lines
    new = {f: lines for f, lines in citing.items() if f not in KNOWN_REMAINDER}
    assert not new, "cite the docs/ page that holds it instead: " + "; ".join(
        f"{f}: lines {', '.join(map(str, lines))}" for f, lines in sorted(new.items()))
    fixed = sorted(KNOWN_REMAINDER - set(citing))
    assert not fixed, f"no longer citing the design notes: remove from KNOWN_REMAINDER: {', '.join(fixed)}"
