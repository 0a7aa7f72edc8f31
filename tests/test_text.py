"""The repository's text states what is true now: no development history in the README,
the docs, the benchmarks' README, the study files' comments, the examples, or the
docstrings and comments of the package, the benchmarks and the studies' scripts. History
goes in CHANGELOG.md (not scanned) and measurements in benchmarks/results/*.json.

A marker is an issue number (a hash and digits), a numbered work session (the word
session and a number), a calendar date (day, month name and year, or an ISO date) or a
phrase that narrates the code's past (the words ``until`` or ``previous`` before what the
code used to do)."""

import io
import json
import pathlib
import re
import tokenize

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]

_MONTHS = "Jan|Feb|Mar|Apr|May|Jun|Jul|Aug|Sep|Oct|Nov|Dec"
MARKERS = {
    "issue number": re.compile(r"(?<![(\w&/'\"])#\d+(?![\w-])"),
    "work session": re.compile(r"\bsessions? \d+|\b(?:this|last|previous|next|earlier|later) session\b", re.I),
    "date": re.compile(rf"\b\d{{1,2}} (?:{_MONTHS})[a-z]* \d{{4}}\b|\b(?:{_MONTHS})[a-z]* \d{{1,2}},? \d{{4}}\b|\b20\d\d-[01]\d-[0-3]\d\b"),
    "history": re.compile(r"\b(?:previous|old|earlier|former) engine\b|\b(?:until|before|since|after) #\d"
                          r"|\bformerly\b", re.I),
}


def markers(text: str) -> list[str]:
    """``"line N: kind: match"`` for every history marker in ``text``."""
    found = []
    for n, line in enumerate(text.splitlines(), 1):
        for kind, rx in MARKERS.items():
            found += [f"line {n}: {kind}: {m.group(0)!r}" for m in rx.finditer(line)]
    return found


def python_prose(path: pathlib.Path) -> str:
    """The comments and string literals of a Python file (docstrings among them), each on
    the line it starts at; code is blanked."""
    lines = path.read_text().splitlines()
    out = [""] * len(lines)
    for tok in tokenize.generate_tokens(io.StringIO("\n".join(lines) + "\n").readline):
        if tok.type in (tokenize.COMMENT, tokenize.STRING):
            for k, part in enumerate(tok.string.splitlines()):
                out[tok.start[0] - 1 + k] += " " + part
    return "\n".join(out)


def toml_comments(path: pathlib.Path) -> str:
    return "\n".join(line.split("#", 1)[1] if "#" in line else "" for line in path.read_text().splitlines())


def notebook_text(path: pathlib.Path) -> str:
    """The notebook's markdown and code cells (not its outputs), one after another."""
    nb = json.loads(path.read_text())
    return "\n".join("".join(c["source"]) for c in nb["cells"])


def prose_files() -> list[pathlib.Path]:
    docs = [p for p in (ROOT / "docs").rglob("*.md")]
    return [ROOT / "README.md", ROOT / "benchmarks" / "README.md", *sorted(docs)]


def code_files() -> list[pathlib.Path]:
    return sorted(p for d in ("dualrotor_jax", "benchmarks", "studies", "examples", "docs")
                  for p in (ROOT / d).rglob("*.py"))


def _read(path: pathlib.Path) -> str:
    if path.suffix == ".py":
        return python_prose(path)
    if path.suffix == ".toml":
        return toml_comments(path)
    if path.suffix == ".ipynb":
        return notebook_text(path)
    return path.read_text()


def _id(path: pathlib.Path) -> str:
    return str(path.relative_to(ROOT))


def test_the_markers_are_found_and_current_facts_pass():
    issue, session, date, iso = "#" + "16", "session" + " 8", "19 Dec" + " 2026", "2026" + "-12-19"
    assert markers(f"until {issue} a lone member ran") and markers(f"({date}, {session})")
    assert markers("the previous" + " engine found") and markers(f"measured on {iso}")
    assert not markers("[Eq. (1)](#1-rotor-dynamics-eq-1), colour '#0072B2', the user's JAX session")
    assert not markers("runs until the window ends; 16 steps per period; region A #")


@pytest.mark.parametrize("path", prose_files(), ids=_id)
def test_prose_states_current_facts(path):
    assert not markers(path.read_text()), f"{_id(path)}: {markers(path.read_text())}"


@pytest.mark.parametrize("path", sorted([*(ROOT / "studies").rglob("*.toml"), *(ROOT / "examples").glob("*.toml"),
                                         *(ROOT / "examples").glob("*.ipynb")]), ids=_id)
def test_study_files_and_examples_state_current_facts(path):
    assert not markers(_read(path)), f"{_id(path)}: {markers(_read(path))}"


@pytest.mark.parametrize("path", code_files(), ids=_id)
def test_docstrings_and_comments_state_current_facts(path):
    found = markers(_read(path))
    assert not found, f"{_id(path)}: {found}"
