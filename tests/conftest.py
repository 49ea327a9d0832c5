import ipaddress
import os
import socket

import mogbench  # noqa: F401  (first: it pins the floating-point kernels before numpy loads, numerics.py)
import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from mogbench.state import ObjectState, State  # noqa: E402

# No test may reach a network beyond this machine: the real backend's client libraries would stop a robot's
# program and upload their own script to whatever answers at the configured address. Every connect (and
# connectionless send) is checked here, in Python and therefore for every library that goes through the
# socket module; ur_rtde's C++ sockets bypass it, which is why CI also runs the real-backend tests inside
# a network namespace that has only loopback (.ci/run).


def _is_loopback(address: object) -> bool:
    if isinstance(address, (str, bytes)):  # AF_UNIX paths never leave the machine
        return True
    if not isinstance(address, tuple) or not address:
        return False
    host = address[0]
    if host in ("localhost", ""):
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False  # a host name: it could resolve anywhere


class NetworkAccessError(AssertionError):
    """A test tried to reach a non-loopback address."""


_real_connect = socket.socket.connect
_real_connect_ex = socket.socket.connect_ex
_real_sendto = socket.socket.sendto


def _guarded_connect(self: socket.socket, address: object) -> None:
    if not _is_loopback(address):
        raise NetworkAccessError(f"test tried to connect to non-loopback address {address!r}")
    return _real_connect(self, address)


def _guarded_connect_ex(self: socket.socket, address: object) -> int:
    if not _is_loopback(address):
        raise NetworkAccessError(f"test tried to connect to non-loopback address {address!r}")
    return _real_connect_ex(self, address)


def _guarded_sendto(self: socket.socket, data: bytes, *args: object) -> int:
    address = args[-1]
    if not _is_loopback(address):
        raise NetworkAccessError(f"test tried to send to non-loopback address {address!r}")
    return _real_sendto(self, data, *args)


socket.socket.connect = _guarded_connect  # type: ignore[method-assign]
socket.socket.connect_ex = _guarded_connect_ex  # type: ignore[method-assign]
socket.socket.sendto = _guarded_sendto  # type: ignore[method-assign]


def square(cx: float, cy: float, side: float, angle: float = 0.0) -> np.ndarray:
    h = side / 2
    v = np.array([[-h, -h], [h, -h], [h, h], [-h, h]])
    c, s = np.cos(angle), np.sin(angle)
    return v @ np.array([[c, s], [-s, c]]) + [cx, cy]


def make_state(*polys: np.ndarray) -> State:
    return State(tuple(ObjectState(i, p) for i, p in enumerate(polys)))


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(1234)
