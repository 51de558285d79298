"""onboard.fileio: one "read a file, map its failures to our error" for every reader (issue 19).

The helper on its own (every failure named, with the file, raised from
None), then every reader that uses it: the message of a missing or
unparsable file is exactly what that reader's own copy of the pattern wrote
before (the format strings are quoted from the removed copies), and a
folder or an unreadable file is now the reader's error too.
"""

from __future__ import annotations

import json
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from onboard.can.dbc import DEMO_SIGNAL_MAP, load_signal_map
from onboard.can.mf4 import is_channel_map, load_channel_map
from onboard.classified_log import read_classified_log
from onboard.csvio import read_csv_columns
from onboard.customer_profile import read_customer_profile
from onboard.damage_matrix import read_damage_matrix
from onboard.durability.part import load_part
from onboard.errors import ConfigError, InputError, SchemaError
from onboard.fileio import FileErrors, read_bytes, read_json, read_text, read_toml
from onboard.vehicle import load_vehicle
from replay.equivalent import read_damage_table
from replay.errors import EquivalentTrackError

LATIN1 = b'[vehicle]\nname = "T\xe9n\xe9r\xe9"\n'


class _Mine(Exception):
    pass


class _MineInvalid(Exception):
    pass


def _raised(fn: Callable[[], Any]) -> Exception:
    try:
        fn()
    except Exception as exc:  # the parser's or the OS's own error, for the expected text
        return exc
    raise AssertionError("expected an exception")


def _write(tmp_path: Path, name: str, content: bytes) -> Path:
    path = tmp_path / name
    path.write_bytes(content)
    return path


# -- the helper ---------------------------------------------------------------------------

def test_reads_text_bytes_toml_and_json(tmp_path: Path) -> None:
    errors = FileErrors(_Mine)
    p = _write(tmp_path, "a.toml", '\ufeffx = 1\n'.encode())
    assert read_bytes(p, errors) == '\ufeffx = 1\n'.encode()
    assert read_text(p, errors, encoding="utf-8-sig") == "x = 1\n"  # the BOM dropped
    assert read_toml(_write(tmp_path, "b.toml", b"[a]\nx = 1.5\n"), errors) == {"a": {"x": 1.5}}
    assert read_json(_write(tmp_path, "c.json", b'{"a": [1, null]}'), errors) == {"a": [1, None]}


def test_missing_file_names_it_and_says_what_to_do(tmp_path: Path) -> None:
    p = tmp_path / "nowhere.toml"
    for read in (read_bytes, read_text, read_toml, read_json):
        with pytest.raises(_Mine) as info:
            read(p, FileErrors(_Mine, "rider file", hint="write one with rider-profile"))
        assert str(info.value) == f"{p}: no such rider file; write one with rider-profile"
        assert info.value.__cause__ is None and info.value.__suppress_context__
    with pytest.raises(_Mine, match=r"^\S+nowhere.toml: no such file$"):
        read_text(p, FileErrors(_Mine))


def test_folder_and_no_permission_are_the_callers_error(tmp_path: Path,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    errors = FileErrors(_Mine, "part file")
    for read in (read_bytes, read_text, read_toml, read_json):
        with pytest.raises(_Mine) as info:
            read(tmp_path, errors)
        assert str(info.value) == (f"{tmp_path}: cannot read: a folder, not a part file; give "
                                   "the path of the part file itself")
    p = _write(tmp_path, "part.toml", b"x = 1\n")

    # The suite may run as root, who reads every file: the OS's answer is simulated.
    def denied(self: Path, *args: Any, **kwargs: Any) -> Any:
        raise PermissionError(13, "Permission denied", str(self))

    monkeypatch.setattr(Path, "read_text", denied)
    monkeypatch.setattr(Path, "read_bytes", denied)
    for read in (read_bytes, read_text, read_toml, read_json):
        with pytest.raises(_Mine) as info:
            read(p, errors)
        assert str(info.value) == (f"{p}: cannot read: permission denied; make the part file "
                                   "readable for this user (chmod u+r) or give another one")


def test_other_os_errors_keep_the_os_message(tmp_path: Path,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    p = _write(tmp_path, "a.csv", b"a\n1\n")

    def broken(self: Path, *args: Any, **kwargs: Any) -> Any:
        raise OSError(5, "Input/output error")

    monkeypatch.setattr(Path, "read_text", broken)
    with pytest.raises(_Mine) as info:
        read_text(p, FileErrors(_Mine, unreadable="cannot read as a text CSV"))
    assert str(info.value) == f"{p}: cannot read as a text CSV ([Errno 5] Input/output error)"


def test_undecodable_text_is_unreadable_or_invalid_as_the_reader_says(tmp_path: Path) -> None:
    p = _write(tmp_path, "latin1.toml", LATIN1)
    decode = _raised(lambda: LATIN1.decode("utf-8"))
    with pytest.raises(_Mine) as info:
        read_toml(p, FileErrors(_Mine, invalid=_MineInvalid))
    assert type(info.value) is _Mine and str(info.value) == f"{p}: cannot read ({decode})"
    with pytest.raises(_MineInvalid) as invalid:
        read_toml(p, FileErrors(_Mine, invalid=_MineInvalid, invalid_message="not valid TOML",
                                undecodable_is_invalid=True))
    assert str(invalid.value) == f"{p}: not valid TOML ({decode})"


def test_invalid_content_is_the_invalid_class_with_the_parsers_words(tmp_path: Path) -> None:
    p = _write(tmp_path, "bad.toml", b"[a\n")
    toml_error = _raised(lambda: tomllib.loads("[a\n"))
    with pytest.raises(_Mine) as info:  # without ``invalid``: the one error class
        read_toml(p, FileErrors(_Mine, invalid_message="not TOML"))
    assert str(info.value) == f"{p}: not TOML ({toml_error})"
    q = _write(tmp_path, "bad.json", b'{"a": ')
    json_error = _raised(lambda: json.loads('{"a": '))
    with pytest.raises(_MineInvalid) as invalid:
        read_json(q, FileErrors(_Mine, invalid=_MineInvalid, invalid_message="not JSON",
                                invalid_hint="truncated?"))
    assert str(invalid.value) == f"{q}: not JSON ({json_error}); truncated?"
    assert invalid.value.__cause__ is None and invalid.value.__suppress_context__


def test_parse_constant_refusal_is_invalid_content(tmp_path: Path) -> None:
    def reject(name: str) -> Any:
        raise ValueError(f"{name} is not JSON")

    p = _write(tmp_path, "nan.json", b"[1, NaN]")
    assert json.loads("[1, NaN]") is not None  # plain json would take it
    with pytest.raises(_MineInvalid, match=r"nan.json: not JSON \(NaN is not JSON\)$"):
        read_json(p, FileErrors(_Mine, invalid=_MineInvalid, invalid_message="not JSON"),
                  parse_constant=reject)


# -- every reader keeps its own messages ------------------------------------------------

def _old_toml_error(content: bytes) -> Exception:
    return _raised(lambda: tomllib.loads(content.decode("utf-8")))


def _old_json_error(content: bytes) -> Exception:
    return _raised(lambda: json.loads(content.decode("utf-8")))


#: (reader, file name, content (None: no file), error class, the removed copy's message).
READERS: list[tuple[str, Callable[[Path], Any], str, bytes | None, type[Exception],
                    Callable[[Path, bytes | None], str]]] = [
    ("vehicle missing", load_vehicle, "v.toml", None, ConfigError,
     lambda p, c: f"{p}: no such vehicle file"),
    ("vehicle bad TOML", load_vehicle, "v.toml", b"[vehicle\n", ConfigError,
     lambda p, c: f"{p}: not a valid TOML file ({_old_toml_error(c or b'')})"),
    ("vehicle not UTF-8", load_vehicle, "v.toml", LATIN1, ConfigError,
     lambda p, c: f"{p}: not a valid TOML file ({_raised(lambda: LATIN1.decode('utf-8'))})"),
    ("profile missing", read_customer_profile, "p.json", None, InputError,
     lambda p, c: f"{p}: no such file"),
    ("profile truncated", read_customer_profile, "p.json", b'{"schema": ', SchemaError,
     lambda p, c: f"{p}: not a JSON document ({_old_json_error(c or b'')}); truncated?"),
    ("CSV missing", read_csv_columns, "a.csv", None, InputError,
     lambda p, c: f"{p}: no such file"),
    ("CSV binary", read_csv_columns, "a.csv", b"\xff\xfe\x00\x01garbage", InputError,
     lambda p, c: (f"{p}: cannot read as a text CSV "
                   f"({_raised(lambda: (c or b'').decode('utf-8-sig'))})")),
    ("part missing", load_part, "part.toml", None, InputError,
     lambda p, c: f"{p}: no such part file"),
    ("part bad TOML", load_part, "part.toml", b"[part\n", InputError,
     lambda p, c: f"{p}: not a TOML file ({_old_toml_error(c or b'')})"),
    ("part not UTF-8", load_part, "part.toml", LATIN1, InputError,
     lambda p, c: f"{p}: cannot read ({_raised(lambda: LATIN1.decode('utf-8'))})"),
    ("matrix missing", read_damage_matrix, "m.json", None, InputError,
     lambda p, c: f"{p}: no such file"),
    ("matrix NaN", read_damage_matrix, "m.json", b'{"values": [[NaN]]}', SchemaError,
     lambda p, c: (f"{p}: not a JSON document (NaN is not valid JSON; write null for a cell "
                   "without a value); is it a damage matrix?")),
    ("classified log missing", read_classified_log, "log.json", None, InputError,
     lambda p, c: f"{p}: no such file"),
    ("damage table missing", read_damage_table, "d.csv", None, EquivalentTrackError,
     lambda p, c: f"{p}: no such file"),
    ("damage table binary", read_damage_table, "d.csv", b"\xff\xfe\x00\x01", EquivalentTrackError,
     lambda p, c: (f"{p}: cannot read as a text CSV "
                   f"({_raised(lambda: (c or b'').decode('utf-8-sig'))})")),
    ("signal map missing", load_signal_map, "s.toml", None, InputError,
     lambda p, c: (f"{p}: no such signal map; give --signals with a TOML map (see "
                   f"{DEMO_SIGNAL_MAP} for the shape)")),
    ("signal map bad TOML", load_signal_map, "s.toml", b"[signals\n", ConfigError,
     lambda p, c: f"{p}: not valid TOML ({_old_toml_error(c or b'')})"),
    ("channel map missing", load_channel_map, "c.toml", None, InputError,
     lambda p, c: f"{p}: no such signal map"),
    ("channel map not UTF-8", load_channel_map, "c.toml", LATIN1, ConfigError,
     lambda p, c: f"{p}: not valid TOML ({_raised(lambda: LATIN1.decode('utf-8'))})"),
]


@pytest.mark.parametrize(("reader", "name", "content", "cls", "message"),
                         [r[1:] for r in READERS], ids=[r[0] for r in READERS])
def test_each_reader_keeps_the_message_of_its_own_copy(
        tmp_path: Path, reader: Callable[[Path], Any], name: str, content: bytes | None,
        cls: type[Exception], message: Callable[[Path, bytes | None], str]) -> None:
    path = tmp_path / name
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(cls) as info:
        reader(path)
    assert type(info.value) is cls
    assert str(info.value) == message(path, content)
    assert info.value.__cause__ is None and info.value.__suppress_context__


@pytest.mark.parametrize("reader", [load_vehicle, read_customer_profile, load_part,
                                    read_damage_matrix, read_classified_log, load_signal_map,
                                    load_channel_map], ids=lambda f: f.__name__)
def test_a_folder_is_the_readers_error_not_an_os_error(tmp_path: Path,
                                                       reader: Callable[[Path], Any]) -> None:
    # Before, load_vehicle, read_customer_profile and the signal maps let IsADirectoryError
    # out as a traceback; now every reader says it is a folder.
    folder = tmp_path / "given.toml"
    folder.mkdir()
    with pytest.raises((InputError, ConfigError), match="cannot read: a folder, not a"):
        reader(folder)


def test_is_channel_map_is_false_for_what_it_cannot_read(tmp_path: Path) -> None:
    assert not is_channel_map(tmp_path / "missing.toml")
    assert not is_channel_map(tmp_path)  # a folder: was IsADirectoryError
    assert not is_channel_map(_write(tmp_path, "bad.toml", b"[signals\n"))
    assert is_channel_map(_write(tmp_path, "c.toml", b'[signals.speed]\nchannel = "v"\n'))
