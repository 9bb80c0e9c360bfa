"""pytest fixtures for the links an emulator serves its driver on. In the plugin's top-level
conftest.py:

    pytest_plugins = ["triadcal.plugins.testing.links"]

`pty_link` and `tcp_link` are the emulator's end (plugins.emulation.links: read(), write(),
drop(), as every emulator of triadcal uses); the driver opens `.url` like any serial port
or pyserial URL. `can_channel` names a python-can virtual channel of the test's own.
"""
from __future__ import annotations

import uuid

import pytest

from triadcal.plugins.emulation.links import PtyLink, TcpLink


@pytest.fixture
def pty_link():
    """A pseudo-terminal pair in raw mode: the emulator holds the master; `url` is the slave's path."""
    link = PtyLink()
    yield link
    link.close()


@pytest.fixture
def tcp_link():
    """A TCP server on 127.0.0.1 for the emulator; `url` is socket://127.0.0.1:PORT."""
    link = TcpLink()
    yield link
    link.close()


@pytest.fixture
def can_channel():
    """A fresh python-can virtual channel name: no other test's frames on it."""
    return f"triadcal-{uuid.uuid4().hex[:8]}"


@pytest.fixture
def can_bus(can_channel):
    """A factory whose every call joins the test's virtual channel with a bus of its own."""
    import can  # only the CAN tests pay for python-can's import

    return lambda: can.Bus(interface="virtual", channel=can_channel)
