"""The order of onboard.can's modules is written once for readers and once for the machine.

The package docstring lists the modules, each importing only those above it
(issue 19 item 3: "one module per format, the suffix table in one place that
imports them all, no module importing the table's module back"); ``make
lint`` checks that order with import-linter's layers contract in
pyproject.toml. These tests keep the two the same list, and the list whole.
"""

from __future__ import annotations

import pkgutil
import re
import tomllib
from pathlib import Path

import onboard.can

ROOT = Path(__file__).resolve().parents[3]


def _docstring_order() -> list[str]:
    doc = onboard.can.__doc__ or ""
    listed = doc[doc.index("Modules (each imports"):doc.index("Nothing here imports")]
    return list(dict.fromkeys(re.findall(r":mod:`~onboard\.can\.(\w+)`", listed)))


def _contract_layers() -> list[list[str]]:
    """The layers of the onboard.can contract, bottom first, each a list of siblings."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    contracts = [c for c in config["tool"]["importlinter"]["contracts"]
                 if c.get("containers") == ["onboard.can"]]
    assert len(contracts) == 1 and contracts[0]["type"] == "layers"
    return [[m.strip() for m in layer.split("|")] for layer in reversed(contracts[0]["layers"])]


def test_the_docstring_lists_every_module_once() -> None:
    modules = {m.name for m in pkgutil.iter_modules(onboard.can.__path__)}
    order = _docstring_order()
    assert sorted(order) == sorted(modules)


def test_the_layers_contract_is_the_docstring_order() -> None:
    layers = _contract_layers()
    level = {m: k for k, layer in enumerate(layers) for m in layer}
    order = _docstring_order()
    assert sorted(level) == sorted(order)
    assert [level[m] for m in order] == sorted(level[m] for m in order), order


def test_the_suffix_table_is_above_every_reader_and_nobody_below_imports_it() -> None:
    from onboard.can.formats import READERS

    level = {m: k for k, layer in enumerate(_contract_layers()) for m in layer}
    for cls in set(READERS.values()):
        module = cls.__module__.rpartition(".")[2]
        assert level[module] < level["formats"], module
