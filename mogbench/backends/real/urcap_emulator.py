"""A loopback TCP emulator of the Robotiq URCap gripper socket, for tests and
the digital twin. It speaks the protocol ``urcap.UrcapGripper`` speaks
(``SET VAR value ...`` -> ``ack``, ``GET VAR`` -> ``VAR value``) and models
the registers: activation takes time, the jaws travel at the commanded speed,
and stop on an object where the ``contact`` hook says one is.

Faults can be injected at any time from the test thread: withheld ``ack``s,
a fault code in FLT, an object lost after the grip, a stalled server.
It listens on 127.0.0.1 only, on an ephemeral port unless told otherwise.
"""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Callable

# Full stroke (0 -> 255) in this many seconds at SPE 255 / SPE 0 (2F-85: 150 mm/s and 20 mm/s over 85 mm).
_STROKE_TIME_FAST_S = 0.085 / 0.150
_STROKE_TIME_SLOW_S = 0.085 / 0.020


class UrcapEmulator:
    def __init__(
        self,
        activation_time_s: float = 0.05,
        time_scale: float = 10.0,
        newline: bool = True,
        contact: Callable[[int, int], int | None] | None = None,
    ) -> None:
        """``time_scale`` speeds the jaws up (tests need not wait real seconds).
        ``contact(from_pos, to_pos)`` returns the raw position at which the jaws
        meet an object on the way, or None; the default is no object."""
        self.activation_time_s = activation_time_s
        self.time_scale = time_scale
        self.newline = newline
        self.contact = contact
        self.lock = threading.RLock()
        self.reg = {"ACT": 0, "GTO": 0, "PRE": 0, "POS": 0, "SPE": 255, "FOR": 0, "STA": 0, "OBJ": 0, "FLT": 0, "ATR": 0}
        self._activate_at: float | None = None
        self._move: tuple[float, float, int, int, int | None] | None = None  # t0, rate, from, to, stop
        # Fault injection.
        self.no_ack_for: set[str] = set()
        self.stalled = False
        self.activation_hangs = False
        self.log: list[str] = []
        self._server = socket.create_server(("127.0.0.1", 0))
        self.port = self._server.getsockname()[1]
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._conns: list[socket.socket] = []

    # -- lifecycle ------------------------------------------------------------------
    def start(self) -> UrcapEmulator:
        t = threading.Thread(target=self._accept_loop, name="urcap-emulator", daemon=True)
        t.start()
        self._threads.append(t)
        return self

    def stop(self) -> None:
        self._stop.set()
        try:
            self._server.close()
        except OSError:
            pass
        for c in list(self._conns):
            try:
                c.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            c.close()
        for t in self._threads:
            t.join(timeout=2.0)

    def __enter__(self) -> UrcapEmulator:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # -- fault injection --------------------------------------------------------------
    def inject_fault(self, code: int) -> None:
        with self.lock:
            self._update()
            self.reg["FLT"] = code
            self._move = None  # a faulted gripper stops

    def lose_object(self) -> None:
        """The held object slips out: the jaws close on to the requested position."""
        with self.lock:
            self._update()
            if self.reg["OBJ"] == 2:
                self.reg["POS"] = self.reg["PRE"]
                self.reg["OBJ"] = 3

    # -- model ----------------------------------------------------------------------------
    def _update(self) -> None:
        now = time.monotonic()
        r = self.reg
        if self._activate_at is not None and not self.activation_hangs and now >= self._activate_at:
            r["STA"], r["POS"], r["OBJ"] = 3, 0, 3
            self._activate_at = None
        if self._move is not None:
            t0, rate, p0, p1, stop = self._move
            end = p1 if stop is None else stop
            travelled = rate * (now - t0)
            if travelled >= abs(end - p0):
                r["POS"] = end
                r["OBJ"] = 3 if stop is None else (2 if p1 > p0 else 1)
                self._move = None
            else:
                r["POS"] = int(round(p0 + travelled * (1 if end >= p0 else -1)))
                r["OBJ"] = 0

    def _start_move(self) -> None:
        r = self.reg
        if r["STA"] != 3 or r["FLT"] != 0:
            if r["STA"] != 3:
                r["FLT"] = 0x07  # the activation bit must be set prior to action
            return
        r["PRE"] = max(0, min(255, r["PRE"]))
        stroke_s = _STROKE_TIME_SLOW_S + (r["SPE"] / 255) * (_STROKE_TIME_FAST_S - _STROKE_TIME_SLOW_S)
        rate = 255 / stroke_s * self.time_scale
        p0, p1 = r["POS"], r["PRE"]
        stop = self.contact(p0, p1) if self.contact is not None else None
        if stop is not None and not min(p0, p1) <= stop <= max(p0, p1):
            stop = None
        self._move = (time.monotonic(), rate, p0, p1, stop)
        r["OBJ"] = 0

    def _handle(self, line: str) -> str | None:
        words = line.split()
        with self.lock:
            self.log.append(line)
            self._update()
            if len(words) >= 3 and words[0] == "SET" and len(words) % 2 == 1:
                pairs = list(zip(words[1::2], words[2::2]))
                if any(k in self.no_ack_for for k, _ in pairs):
                    return None
                try:
                    values = [(k, int(v)) for k, v in pairs]
                except ValueError:
                    return "?"
                go = False
                for k, v in values:
                    if k not in self.reg or k in ("STA", "OBJ", "FLT"):
                        return "?"
                    if k == "POS":
                        self.reg["PRE"] = v  # a written POS is the request; PRE echoes it
                    elif k == "ACT":
                        self.reg["ACT"] = v
                        if v == 0:
                            self.reg.update(STA=0, GTO=0, FLT=0, OBJ=0)
                            self._move = self._activate_at = None
                        elif self.reg["STA"] != 3:
                            self.reg["STA"] = 1
                            self._activate_at = time.monotonic() + self.activation_time_s
                    else:
                        self.reg[k] = v
                    go = go or (k == "GTO" and v == 1) or (k == "POS" and self.reg["GTO"] == 1)
                if go:
                    self._start_move()
                return "ack"
            if len(words) == 2 and words[0] == "GET" and words[1] in self.reg:
                return f"{words[1]} {self.reg[words[1]]}"
            return "?"

    def _accept_loop(self) -> None:
        self._server.settimeout(0.1)
        while not self._stop.is_set():
            try:
                conn, _ = self._server.accept()
            except (TimeoutError, OSError):
                continue
            self._conns.append(conn)
            t = threading.Thread(target=self._serve, args=(conn,), daemon=True)
            t.start()
            self._threads.append(t)

    def _serve(self, conn: socket.socket) -> None:
        buf = b""
        conn.settimeout(0.1)
        with conn:
            while not self._stop.is_set():
                try:
                    chunk = conn.recv(4096)
                except TimeoutError:
                    continue
                except OSError:
                    return
                if not chunk:
                    return
                buf += chunk
                while b"\n" in buf:
                    raw, buf = buf.split(b"\n", 1)
                    if self.stalled:
                        continue
                    reply = self._handle(raw.decode("ascii", "replace").strip())
                    if reply is not None and not self.stalled:
                        try:
                            conn.sendall(reply.encode() + (b"\n" if self.newline else b""))
                        except OSError:
                            return
