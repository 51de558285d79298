"""motoprofile.personas: the demo's persona files, read through onboard.fileio."""

from __future__ import annotations

from pathlib import Path

import pytest

from motoprofile.personas import load_personas
from onboard.errors import ConfigError


def test_the_shipped_personas_load() -> None:
    names = {p.name for p in load_personas()}
    assert {"commuter", "tourer", "sporty", "offroad"} <= names


@pytest.mark.parametrize(("make", "message"), [
    (lambda d: d / "missing.toml", "no such personas file"),
    (lambda d: d, "a folder, not a personas file"),
    (lambda d: _write(d, "[persona.a\n"), "not valid TOML"),
])
def test_unreadable_persona_files_are_config_errors(tmp_path: Path, make, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        load_personas(make(tmp_path))


def _write(folder: Path, text: str) -> Path:
    p = folder / "personas.toml"
    p.write_text(text, encoding="utf-8")
    return p
