"""python-can's internals stay in one adapter; python-can's own configuration picks the bus.

Issue 18 item 4: "Do not override private python-can internals where a public
hook exists ...: use public API, or keep the override in one small, tested
adapter with the python-can version range it was checked against." And
"--bus optional; without it, python-can's own configuration (CAN_INTERFACE,
CAN_CHANNEL, CAN_BITRATE, ~/.canrc, can.ini) picks the bus, as can.Bus() does".
"""

from __future__ import annotations

import ast
import socket
from pathlib import Path

import can
import pytest

import onboard
from onboard.can import pycan_adapter
from onboard.can.bus import bus_from_config, open_bus
from onboard.can.pycan_adapter import (
    _INTERNALS,
    CHECKED_RANGE,
    internals_problem,
    loopback_multicast_bus,
    python_can_version,
)
from onboard.errors import ConfigError

ONBOARD = Path(onboard.__file__).parent


def test_the_installed_python_can_is_in_the_checked_range() -> None:
    # If this fails, python-can was upgraded: re-check the adapter's overrides against
    # the new version's sources and widen CHECKED_RANGE.
    low, high = CHECKED_RANGE
    assert low <= python_can_version() < high, can.__version__
    assert internals_problem() is None


def test_every_internal_name_the_adapter_uses_is_listed_and_present() -> None:
    import importlib

    for module, name in _INTERNALS:
        owner = importlib.import_module(module)
        for part in name.split("."):
            owner = getattr(owner, part)
    source = Path(pycan_adapter.__file__).read_text()
    for name in ("_recv_internal", "dissect_can_frame", "_create_socket",
                 "is_msgpack_installed", "DEFAULT_GROUP_IPv4"):
        assert name in source and any(name in n for _, n in _INTERNALS), name


def _private_python_can_uses(path: Path) -> list[str]:
    """Names of python-can's internals a module uses: ``from can.x import _y``,
    imports from python-can's implementation modules, overrides of ``_recv_internal``
    or ``_create_socket``, and calls of a python-can class's ``__init__``."""
    tree = ast.parse(path.read_text())
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("can"):
            deep = node.module.count(".") >= 2 and not node.module.startswith("cantools")
            found += [f"{node.module}.{a.name}" for a in node.names
                      if a.name.startswith("_") or deep]
        elif isinstance(node, ast.FunctionDef) and node.name in ("_recv_internal",
                                                                   "_create_socket"):
            found.append(f"def {node.name}")
        elif (isinstance(node, ast.Attribute) and node.attr == "__init__"
              and isinstance(node.value, ast.Attribute)
              and isinstance(node.value.value, ast.Name) and node.value.value.id == "can"):
            found.append(f"can.{node.value.attr}.__init__")
    return found


def test_no_module_outside_the_adapter_touches_python_can_internals() -> None:
    users = {str(p.relative_to(ONBOARD)): _private_python_can_uses(p)
             for p in sorted(ONBOARD.rglob("*.py")) if p.name != "pycan_adapter.py"}
    assert {k: v for k, v in users.items() if v} == {}
    # ... and the check would see them: the adapter itself has them all.
    mine = _private_python_can_uses(Path(pycan_adapter.__file__))
    assert "def _recv_internal" in mine and "def _create_socket" in mine
    assert "can.BusABC.__init__" in mine


def test_an_unchecked_python_can_falls_back_or_says_so(monkeypatch) -> None:
    monkeypatch.setattr(pycan_adapter, "CHECKED_RANGE", ((9, 0), (9, 1)))
    why = internals_problem()
    assert why is not None and "outside the range" in why and can.__version__ in why
    with pytest.raises(ConfigError, match="leave loopback out"):
        loopback_multicast_bus("239.74.163.9")


def test_a_missing_internal_is_named(monkeypatch) -> None:
    monkeypatch.setattr(pycan_adapter, "_INTERNALS",
                        (("can.interfaces.socketcan.socketcan", "no_such_function"),))
    assert internals_problem() == (f"python-can {can.__version__} has no "
                                   "can.interfaces.socketcan.socketcan.no_such_function")


def test_loopback_multicast_still_works_through_the_adapter() -> None:
    pytest.importorskip("msgpack", reason="python-can's udp_multicast needs msgpack")
    rx = open_bus("udp_multicast:239.74.163.11", {"loopback": True})
    tx = open_bus("udp_multicast:239.74.163.11", {"loopback": True})
    try:
        sock = rx._multicast._socket  # the adapter's socket: TTL 0, never leaves the host
        assert sock.getsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL) == 0
        tx.send(can.Message(arbitration_id=0x321, data=b"xy"))
        msg = rx.recv(2.0)
        assert msg is not None and msg.arbitration_id == 0x321
    finally:
        rx.shutdown()
        tx.shutdown()


# -- python-can's own configuration -----------------------------------------------------

@pytest.fixture
def no_config(tmp_path: Path, monkeypatch) -> Path:
    """A HOME without python-can files and no CAN_* variables."""
    for var in ("CAN_INTERFACE", "CAN_CHANNEL", "CAN_BITRATE", "CAN_CONFIG"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.setattr(can, "rc", {})
    monkeypatch.setattr(can.util, "CONFIG_FILES", ["~/can.conf", "~/.can", "~/.canrc"])
    return tmp_path


def test_the_environment_names_the_bus(no_config, monkeypatch) -> None:
    monkeypatch.setenv("CAN_INTERFACE", "virtual")
    monkeypatch.setenv("CAN_CHANNEL", "from-env")
    monkeypatch.setenv("CAN_BITRATE", "500000")
    assert bus_from_config() == ("virtual:from-env", {"bitrate": 500000})
    # --bus-option wins over the configuration, as can.Bus(**kwargs) does.
    assert bus_from_config({"bitrate": 250000}) == ("virtual:from-env", {})


def test_a_canrc_names_the_bus(no_config) -> None:
    (no_config / ".canrc").write_text("[default]\ninterface = virtual\nchannel = from-rc\n"
                                      "bitrate = 125000\nreceive_own_messages = True\n")
    spec, options = bus_from_config()
    assert spec == "virtual:from-rc"
    assert options == {"bitrate": 125000, "receive_own_messages": True}
    bus = open_bus(spec, options)
    try:
        assert bus.channel_info == "Virtual bus channel from-rc"
    finally:
        bus.shutdown()


def test_no_configuration_says_what_to_do(no_config) -> None:
    with pytest.raises(ConfigError, match=r"give --bus INTERFACE:CHANNEL .* CAN_INTERFACE"):
        bus_from_config()


def test_an_unknown_interface_in_the_configuration_is_named(no_config, monkeypatch) -> None:
    monkeypatch.setenv("CAN_INTERFACE", "warp_drive")
    with pytest.raises(ConfigError, match="warp_drive"):
        bus_from_config()
