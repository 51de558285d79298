"""``motoprofile`` without the ``fleet`` extra: one line saying what to install, not a traceback.

The server and database stack (uvicorn, uvloop, httptools, SQLAlchemy, Alembic) is
the ``fleet`` extra. A child interpreter hides those modules, as on an onboard unit
that installed plain ``motoprofile``, and runs the command line there.
"""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib
from pathlib import Path

from motoprofile.cli import _FLEET_EXTRA_MODULES

ROOT = Path(__file__).resolve().parents[2]

_WITHOUT_FLEET_EXTRA = """
import sys

class _Missing:
    def find_spec(self, name, path=None, target=None):
        if name.partition(".")[0] in {names!r}:
            raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
        return None

sys.meta_path.insert(0, _Missing())
from motoprofile.cli import main
sys.exit(main(sys.argv[1:]))
"""


def _run(tmp_path: Path, *argv: str) -> subprocess.CompletedProcess[str]:
    code = _WITHOUT_FLEET_EXTRA.format(names=set(_FLEET_EXTRA_MODULES))
    return subprocess.run([sys.executable, "-c", code, *argv], cwd=tmp_path, text=True,
                          capture_output=True, timeout=120, check=False)


def test_fleet_serve_without_the_extra_says_what_to_install(tmp_path: Path) -> None:
    done = _run(tmp_path, "fleet", "serve", "--port", "0")
    assert done.returncode == 2
    assert done.stdout == ""
    assert done.stderr.count("\n") == 1, done.stderr
    assert done.stderr.startswith("motoprofile: error: ")
    assert "pip install 'motoprofile[fleet]'" in done.stderr
    assert list(tmp_path.iterdir()) == []  # refused before it wrote a database


def test_the_other_commands_need_no_fleet_extra(tmp_path: Path) -> None:
    for argv in (["--help"], ["onboard", "classify", "--help"], ["replay", "track", "--help"],
                 ["fleet", "serve", "--help"]):
        done = _run(tmp_path, *argv)
        assert done.returncode == 0, (argv, done.stderr)


def test_the_guarded_modules_are_the_fleet_extra() -> None:
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    requirements = extras["project"]["optional-dependencies"]["fleet"]
    names = {re.match(r"[A-Za-z0-9_.-]+", r).group(0).lower() for r in requirements}
    assert names == set(_FLEET_EXTRA_MODULES)
