"""replay.loads.cell: the part of the matrix machinery below the kinds (issue 19).

The kinds (lateral, longitudinal) build on :mod:`replay.loads.cell`, the
registry :mod:`replay.loads.kinds` imports them and :mod:`replay.loads.matrix`
imports the registry: no import cycle in ``replay.loads`` (the structure
report of ``tools/structure.py`` on this repository), and the loads each
kind's spec names are the loads :func:`loads_of` and the settings' checks
know.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

from replay.loads import LoadModelError, kinds, lateral, longitudinal, matrix
from replay.loads.cell import LOADS, MatrixSettings, loads_of

ROOT = Path(__file__).resolve().parents[3]


def _structure():
    """tools/structure.py as a module (it is a script outside the packages)."""
    spec = importlib.util.spec_from_file_location("structure", ROOT / "tools" / "structure.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["structure"] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def test_no_module_of_replay_loads_is_in_an_import_cycle() -> None:
    report = _structure().analyse(ROOT)
    assert report["summary"]["modules"] > 100  # the real tree was read
    in_cycles = [m for c in report["cycles"] for m in c["modules"]
                 if m.startswith("replay.loads")]
    assert in_cycles == []


def test_no_kind_imports_the_registry_or_the_matrix_module() -> None:
    s = _structure()
    modules = s.module_files(ROOT, s.find_packages(ROOT))
    edges = {(i.importer, i.target)
             for i in s.collect_imports(modules, s.extension_modules(ROOT, modules))}
    for kind in ("replay.loads.lateral", "replay.loads.longitudinal"):
        assert (kind, "replay.loads.kinds") not in edges
        assert (kind, "replay.loads.matrix") not in edges
        assert (kind, "replay.loads.cell") in edges
    assert ("replay.loads.kinds", "replay.loads.lateral") in edges
    assert ("replay.loads.kinds", "replay.loads.longitudinal") in edges
    assert ("replay.loads.matrix", "replay.loads.kinds") in edges


def test_loads_of_each_kind_are_the_loads_of_its_spec() -> None:
    assert loads_of("vertical") == LOADS == matrix.LOADS
    assert loads_of("lateral") == tuple(kinds.spec("lateral").loads) == tuple(
        lateral.LATERAL_LOADS)
    assert loads_of("longitudinal") == tuple(kinds.spec("longitudinal").loads) == tuple(
        longitudinal.LONGITUDINAL_LOADS)
    assert kinds.spec("lateral") is lateral.SPEC
    assert kinds.spec("longitudinal") is longitudinal.SPEC
    with pytest.raises(ValueError, match="no kind spec for 'vertical'"):
        kinds.spec("vertical")
    with pytest.raises(ValueError, match="no kind spec for 'torsion'"):
        loads_of("torsion")


def test_matrix_module_still_names_the_cell_machinery() -> None:
    # replay.loads.matrix re-exports what moved down (the CLI, bench/ and users import it there).
    from replay.loads import cell

    for name in ("MatrixSettings", "CellResult", "manoeuvre_cell", "manoeuvre_road_m",
                 "loads_of", "LOADS"):
        assert getattr(matrix, name) is getattr(cell, name)
        assert name in matrix.__all__


def test_settings_check_limits_against_the_loads_of_every_kind() -> None:
    every = [name for kind in ("vertical", "lateral", "longitudinal") for name in loads_of(kind)]
    MatrixSettings(service_limits_n={name: 1.0 for name in every})
    with pytest.raises(LoadModelError, match="unknown loads \\['fq_front_n'\\]"):
        MatrixSettings(misuse_limits_n={"fq_front_n": 1.0})
