"""Test-only oracles live outside the packages (issue 19, item 2).

``fleet.population._reference``, ``replay.synthetic`` and
``replay.equivalent.enumerate_selection`` were test oracles and inputs shipped
in the wheel. They are :mod:`testsupport` now (``tests/support``, on pytest's
``pythonpath``; the bench scripts reach it through ``bench/_testsupport.py``),
and the packages no longer hold them.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import replay.equivalent

ROOT = Path(__file__).resolve().parent.parent


def test_the_packages_hold_no_test_oracle() -> None:
    assert importlib.util.find_spec("replay.synthetic") is None
    assert importlib.util.find_spec("fleet.population._reference") is None
    assert not hasattr(replay.equivalent, "enumerate_selection")
    assert "enumerate_selection" not in replay.equivalent.__all__


def test_test_support_is_outside_every_package() -> None:
    import testsupport.equivalent_enumeration
    import testsupport.population_reference
    import testsupport.synthetic_profiles

    support = ROOT / "tests" / "support" / "testsupport"
    for module in (testsupport.equivalent_enumeration, testsupport.population_reference,
                   testsupport.synthetic_profiles):
        assert module.__file__ is not None
        assert Path(module.__file__).resolve().parent == support


def test_bench_scripts_reach_the_test_support(tmp_path: Path) -> None:
    # As `python bench/NAME.py` runs them: bench/ first on sys.path, any working directory.
    code = ("import sys; sys.path.insert(0, sys.argv[1]); import _testsupport; "
            "from testsupport.equivalent_enumeration import enumerate_selection; "
            "print(enumerate_selection([[3.0], [1.0], [2.0]], 0.5))")
    out = subprocess.run([sys.executable, "-c", code, str(ROOT / "bench")], cwd=tmp_path,
                         capture_output=True, text=True, check=True, timeout=120)
    # Segment 0 alone keeps half of the total damage 6 with the highest d_comp.
    assert out.stdout.strip() == "((0,), 3.0)"
