"""docs/architecture.md: every name it points at exists, every section the code cites is there.

Docstrings and tests cite the document by section name (``docs/architecture.md
§4.2 "Decoded-signal CSV"``); a renamed heading or a moved function must fail
here, not leave a citation pointing nowhere.
"""

from __future__ import annotations

import importlib
import re
from pathlib import Path
from types import ModuleType

DOC = Path(__file__).resolve().parent.parent / "docs" / "architecture.md"
TEXT = DOC.read_text(encoding="utf-8")

#: The sections docstrings and tests cite (they cited the founders' brief by these names
#: before it had numbers); keep number and name when editing the document.
CITED_SECTIONS = [
    "3.2 ISO 8608 classes and octave bands",
    "3.3 Road synthesis",
    "3.4 Speed bins",
    "4.2 Decoded-signal CSV",
    "4.4 Signal map",
    "4.5 Vehicle file",
    "4.8 Histogram and matrix shapes",
    "4.12 Track exports",
    "5. Exact shapes that scripts rely on",
    "5.1 Command line",
    "5.2 Fleet HTTP API",
]

_DOTTED = re.compile(r"`((?:onboard|fleet|replay|motoprofile)(?:\.[A-Za-z_]\w*)+)`")


def _resolve(dotted: str) -> tuple[ModuleType, object]:
    parts = dotted.split(".")
    for k in range(len(parts), 0, -1):
        try:
            module = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        obj: object = module
        for name in parts[k:]:
            obj = getattr(obj, name)
        return module, obj
    raise ImportError(dotted)


def test_cited_sections_exist() -> None:
    headings = {line.lstrip("#").strip() for line in TEXT.splitlines() if line.startswith("#")}
    assert [s for s in CITED_SECTIONS if s not in headings] == []


def test_section_numbers_are_unique() -> None:
    numbers = re.findall(r"^#{2,3} (\d+(?:\.\d+)?)\.? ", TEXT, flags=re.M)
    assert len(numbers) == len(set(numbers))


def test_named_code_exists() -> None:
    names = sorted(set(_DOTTED.findall(TEXT)))
    assert len(names) > 100
    missing = []
    for dotted in names:
        try:
            _resolve(dotted)
        except (ImportError, AttributeError):
            missing.append(dotted)
    assert missing == []


def test_names_beside_a_dotted_name_exist() -> None:
    """In a table's code cell, ```mod.f`, `g``` means ``mod.g`` too."""
    missing = []
    for line in TEXT.splitlines():
        if not line.startswith("|"):
            continue
        owner: ModuleType | None = None
        for token in re.findall(r"`([^`]+)`", line.strip("|").split("|")[-1]):
            if _DOTTED.fullmatch(f"`{token}`"):
                owner, obj = _resolve(token)
                if isinstance(obj, ModuleType):
                    owner = obj
            elif owner is not None and re.fullmatch(r"[A-Za-z_]\w*", token):
                if not hasattr(owner, token):
                    missing.append(f"{owner.__name__}.{token}")
    assert missing == []


_CITATION = re.compile(r"docs/architecture\.md §(\d+(?:\.\d+)?)")
_ROOT = DOC.parent.parent
_PACKAGES = ("onboard", "fleet", "replay", "motoprofile", "tests", "bench", "tools")


def _code_files() -> list[Path]:
    return [f for pkg in _PACKAGES for f in sorted((_ROOT / pkg).rglob("*.py"))
            if "node_modules" not in f.parts]


def test_every_citation_in_the_code_names_a_section_of_the_document() -> None:
    numbers = set(re.findall(r"^#{2,3} (\d+(?:\.\d+)?)\.? ", TEXT, flags=re.M))
    cited = {}
    for f in _code_files():
        for n in _CITATION.findall(f.read_text(encoding="utf-8")):
            cited.setdefault(n.rstrip("."), []).append(str(f.relative_to(_ROOT)))
    assert len(cited) >= 10  # the docstrings and tests do cite it
    assert {n: files for n, files in cited.items() if n not in numbers} == {}


def test_no_code_cites_a_document_the_repository_does_not_have() -> None:
    # The founders' brief (DESIGN.md) lives outside the repository: a clone
    # must explain itself, so code cites docs/architecture.md instead.
    stale = [str(f.relative_to(_ROOT)) for f in _code_files()
             if re.search(r"\bDESIGN\.md\b", f.read_text(encoding="utf-8"))
             and f.name != "test_architecture_doc.py"]
    assert stale == []
