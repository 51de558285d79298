"""onboard has no import cycles (issue 19: "No import cycles between modules").

The last three were onboard.can.blf <-> onboard.can.formats (the suffix table
patched at import time), onboard.signals <-> onboard.decoded_csv and
onboard.cli.classify <-> onboard.cli.classify_batch. ``make lint`` checks the
same with import-linter (the acyclic_siblings contract of ``onboard``); here
the repository's own report (tools/structure.py) says it, and the modules
that used to close a cycle are checked by name, lazy imports included.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _imported_modules(path: Path) -> set[str]:
    """Every module ``path`` imports, at the top or inside functions."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
            found.update(f"{node.module}.{a.name}" for a in node.names)
    return found


def test_the_structure_report_finds_no_cycle_in_onboard() -> None:
    done = subprocess.run([sys.executable, str(ROOT / "tools" / "structure.py"), "--json"],
                          capture_output=True, text=True, check=True, timeout=120)
    cycles = json.loads(done.stdout)["cycles"]
    assert [c["modules"] for c in cycles
            if any(m.split(".")[0] == "onboard" for m in c["modules"])] == []


def test_the_lower_modules_do_not_import_the_upper_ones() -> None:
    below = {
        # The suffix table imports every format; no format imports the table.
        "onboard/can/blf.py": {"onboard.can.formats"},
        # signals is the public face over the decoded-CSV reader and the unit checks.
        "onboard/decoded_csv.py": {"onboard.signals"},
        "onboard/unit_checks.py": {"onboard.signals", "onboard.decoded_csv"},
        # The batch runs the shared single-file path, not the command module.
        "onboard/cli/classify_batch.py": {"onboard.cli.classify"},
        "onboard/cli/_classify.py": {"onboard.cli.classify", "onboard.cli.classify_batch"},
    }
    for name, upper in below.items():
        assert _imported_modules(ROOT / name) & upper == set(), name
