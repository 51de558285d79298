"""tools/structure.py: the structure report finds exactly what a tree holds.

A tiny synthetic tree with one known cycle, one known private cross-package
import, one test-helper import and one library import of CLI code must give
exactly those; the real tree must parse and count every module.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "tools" / "structure.py"


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True,
                          text=True, check=False, timeout=120)


def write(root: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


def synthetic_tree(root: Path) -> None:
    write(root, {
        "onboard/__init__.py": "",
        # A cycle a -> b -> a, one side lazy (it still counts).
        "onboard/a.py": "from onboard.b import thing\n",
        "onboard/b.py": "thing = 1\n\ndef f():\n    from . import a\n    return a\n",
        "onboard/_priv.py": "secret = 2\n",
        "onboard/testing.py": "def helper():\n    return 3\n",
        "onboard/_kernel.c": "/* a compiled module: not an object of onboard/__init__ */\n",
        "onboard/uses_kernel.py": "from onboard import _kernel\n",
        "onboard/cli/__init__.py": "",
        "onboard/cli/simulate.py": "def play():\n    return 4\n",
        "fleet/__init__.py": "",
        # Private module of another package: reported. Private object of its own: not.
        "fleet/x.py": "from onboard._priv import secret\nfrom fleet.y import _inner\n",
        "fleet/y.py": "_inner = 5\nimport numpy\n",
        # A test helper and CLI code imported by library code.
        "fleet/z.py": "import onboard.testing\nfrom onboard.cli.simulate import play\n",
        "fleet/__main__.py": "from fleet.x import secret\n",
        # Never packages: tests/ and a folder without __init__.py.
        "tests/__init__.py": "",
        "tests/test_x.py": "from onboard._priv import secret\n",
        "scripts/tool.py": "from onboard._priv import secret\n",
    })


def test_synthetic_tree_reports_exactly_its_cycle_and_private_import(tmp_path: Path) -> None:
    synthetic_tree(tmp_path)
    done = run("--root", str(tmp_path), "--json")
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)

    assert report["packages"] == ["fleet", "onboard"]
    assert report["module_names"] == [
        "fleet", "fleet.__main__", "fleet.x", "fleet.y", "fleet.z",
        "onboard", "onboard._priv", "onboard.a", "onboard.b", "onboard.cli",
        "onboard.cli.simulate", "onboard.testing", "onboard.uses_kernel",
    ]
    assert report["modules"] == {"fleet": 5, "onboard": 8, "onboard.cli": 2}

    assert [c["modules"] for c in report["cycles"]] == [["onboard.a", "onboard.b"]]
    assert report["cycles"][0]["example"] == ["onboard.a", "onboard.b", "onboard.a"]
    assert [e["lazy"] for e in report["cycles"][0]["edges"]] == [False, True]

    private = report["private_cross_package_imports"]
    assert [(p["importer"], p["line"], p["target"], p["private"]) for p in private] == [
        ("fleet.x", 1, "onboard._priv", ["_priv"]),
    ]
    helpers = report["test_helper_imports"]
    assert [(h["importer"], h["helpers"]) for h in helpers] == [
        ("fleet.z", ["onboard.testing"]),
    ]
    cli = report["library_imports_of_cli"]
    assert [(c["importer"], c["target"], c["names"]) for c in cli] == [
        ("fleet.z", "onboard.cli.simulate", ["play"]),
    ]
    assert report["layer_breaches"] == []
    assert report["summary"] == {
        "modules": 13, "cycles": 1, "modules_in_cycles": 2,
        "private_cross_package_imports": 1, "test_helper_imports": 1,
        "layer_breaches": 0, "library_imports_of_cli": 1,
    }


def test_layer_breach_and_check_exit_status(tmp_path: Path) -> None:
    write(tmp_path, {
        "onboard/__init__.py": "",
        "onboard/base.py": "import fleet.top\n",
        "fleet/__init__.py": "",
        "fleet/top.py": "x = 1\n",
        # Inside fleet: a router querying a repository; a service using one is fine.
        "fleet/api/__init__.py": "",
        "fleet/api/health.py": "from fleet.repositories import logs\n",
        "fleet/services/__init__.py": "",
        "fleet/services/ingest.py": "from fleet.repositories.logs import insert\n",
        "fleet/repositories/__init__.py": "",
        "fleet/repositories/logs.py": "def insert():\n    pass\n",
    })
    done = run("--root", str(tmp_path), "--json", "--check")
    assert done.returncode == 1
    breaches = json.loads(done.stdout)["layer_breaches"]
    assert [(b["importer"], b["target"]) for b in breaches] == [
        ("fleet.api.health", "fleet.repositories.logs"),
        ("onboard.base", "fleet.top"),
    ]

    (tmp_path / "onboard" / "base.py").write_text("x = 2\n")
    (tmp_path / "fleet" / "api" / "health.py").write_text("from fleet.services import ingest\n")
    assert run("--root", str(tmp_path), "--check").returncode == 0


def test_repository_tree() -> None:
    done = run("--json")
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["packages"] == ["fleet", "motoprofile", "onboard", "replay"]
    on_disk = {
        p for p in ROOT.glob("*/**/*.py")
        if p.parts[len(ROOT.parts)] in report["packages"]
    }
    assert report["summary"]["modules"] == len(on_disk)
    # A compiled kernel is a module, not a name of its package: no cycle through it.
    assert not any("onboard.durability._kernel" in c["modules"] for c in report["cycles"])
    text = run()
    assert text.returncode == 0
    assert text.stdout.startswith("modules per package\n")
    assert "import cycles:" in text.stdout


def test_the_repository_tree_has_nothing_to_report() -> None:
    # Issue 19's "Done when": 0 cycles, 0 private cross-package imports, no test
    # helper, layer breach or command module imported by library code. The
    # import-linter contracts check the layers; this checks all of the report.
    done = run("--check")
    assert done.returncode == 0, done.stdout
    summary = json.loads(run("--json").stdout)["summary"]
    assert {k: v for k, v in summary.items() if k != "modules"} == {
        k: 0 for k in summary if k != "modules"}, summary
