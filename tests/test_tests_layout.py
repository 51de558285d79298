"""The tests mirror the packages (house style, issue 19 item 9).

Every folder under ``tests/<package>/`` names a sub-package of ``<package>``,
and the fleet's layers each have their folder (``tests/fleet/api`` for
``fleet/api``, ...), as ``tests/onboard`` and ``tests/replay`` do.
"""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _test_folders(package: str) -> list[str]:
    base = ROOT / "tests" / package
    return sorted(p.name for p in base.iterdir()
                  if p.is_dir() and not p.name.startswith((".", "_")) and any(p.glob("test_*.py")))


@pytest.mark.parametrize("package", ["onboard", "fleet", "replay"])
def test_every_test_folder_names_a_sub_package(package: str) -> None:
    for folder in _test_folders(package):
        assert (ROOT / package / folder / "__init__.py").is_file(), f"tests/{package}/{folder}"


def test_fleet_tests_have_a_folder_per_layer() -> None:
    assert {"api", "cli", "db", "population", "services", "dashboard"} <= set(
        _test_folders("fleet"))
    # What tests one layer lives in its folder, not beside the cross-cutting tests.
    flat = sorted(p.name for p in (ROOT / "tests" / "fleet").glob("test_*.py"))
    assert [n for n in flat if n.startswith(("test_api_", "test_cli", "test_population"))] == []
