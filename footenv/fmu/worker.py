"""The Python worker process behind the native FootProsthesis FMU library.

``fmi2Instantiate`` (FMI 3.0: ``fmi3InstantiateCoSimulation``) starts
``<python> -E <resources>/footprosthesis_worker.py <socket fd> <instance name> <fmi2|fmi3>``;
that script checks the dependencies, puts the
FMU's ``resources`` folder first on ``sys.path`` (so the footenv packed in the
FMU is the one imported) and calls :func:`serve`. The worker then answers the
library's requests on the socket until it is told to quit or the socket
closes (the master process ended), one :class:`footenv.fmu.slave.FootSlave`
per worker. The library bounds its wait for each reply (the parameter
``worker_timeout``, :mod:`footenv.fmu.interface`); a worker that does not
answer in time is killed. The frames, op codes and layouts are those of :mod:`footenv.fmu.wire`
(the library's ``native/wire.h`` is generated from it).
"""

from __future__ import annotations

import os
import socket
import struct
import sys
import traceback

from .slave import FmiError, FootSlave, Status
from .wire import Op, reply_format, request_format

_GETS = {Op.GET_REAL: "Real", Op.GET_INTEGER: "Integer", Op.GET_BOOLEAN: "Boolean", Op.GET_STRING: "String"}
_SETS = {Op.SET_REAL: "Real", Op.SET_INTEGER: "Integer", Op.SET_BOOLEAN: "Boolean", Op.SET_STRING: "String"}


class _Reader:
    def __init__(self, data: bytes):
        self.data, self.at = memoryview(data), 0

    def take(self, fmt: str):
        values = struct.unpack_from(fmt, self.data, self.at)
        self.at += struct.calcsize(fmt)
        return values

    def u32(self) -> int:
        return self.take("=I")[0]

    def array(self, code: str) -> list:
        n = self.u32()
        return list(self.take(f"={n}{code}")) if n else []

    def text(self) -> str:
        n = self.u32()
        raw = bytes(self.data[self.at:self.at + n])
        self.at += n
        return raw.decode("utf-8", errors="replace")

    def blob(self) -> bytes:
        n = self.u32()
        raw = bytes(self.data[self.at:self.at + n])
        self.at += n
        return raw


def _text(value: str) -> bytes:
    raw = value.encode("utf-8")
    return struct.pack("=I", len(raw)) + raw


class Channel:
    """Framed messages on a connected stream socket."""

    def __init__(self, sock: socket.socket):
        self.sock = sock

    def receive(self) -> bytes | None:
        head = self._exactly(4)
        if head is None:
            return None
        (size,) = struct.unpack("=I", head)
        return self._exactly(size) if size else b""

    def _exactly(self, size: int) -> bytes | None:
        chunks, left = [], size
        while left:
            chunk = self.sock.recv(min(left, 1 << 20))
            if not chunk:
                return None
            chunks.append(chunk)
            left -= len(chunk)
        return b"".join(chunks)

    def reply(self, status: int, logs, body: bytes = b"") -> None:
        parts = [struct.pack("=BI", int(status), len(logs))]
        for level, message in logs:
            parts.append(struct.pack("=B", int(level)) + _text(message))
        parts.append(body)
        payload = b"".join(parts)
        self.sock.sendall(struct.pack("=I", len(payload)) + payload)


def _handle(slave: FootSlave, op: int, r: _Reader) -> bytes:
    """Carry out one request; returns the result bytes or raises FmiError."""
    if op == Op.SETUP:
        tolerance_defined, tolerance, start, stop_defined, stop = r.take(request_format(Op.SETUP))
        slave.setup_experiment(bool(tolerance_defined), tolerance, start, bool(stop_defined), stop)
    elif op == Op.ENTER_INIT:
        slave.enter_initialization_mode()
    elif op == Op.EXIT_INIT:
        slave.exit_initialization_mode()
    elif op == Op.TERMINATE:
        slave.terminate()
    elif op == Op.RESET:
        slave.reset()
    elif op == Op.DO_STEP:
        t, h, _no_set_prior = r.take(request_format(Op.DO_STEP))
        slave.do_step(t, h)
    elif op in _GETS:
        kind = _GETS[op]
        values = slave.get(kind, r.array("I"))
        if kind == "Real":
            return struct.pack(f"={len(values)}d", *values)
        if kind == "String":
            return b"".join(_text(value) for value in values)
        return struct.pack(f"={len(values)}i", *(int(value) for value in values))
    elif op in _SETS:
        kind = _SETS[op]
        refs = r.array("I")
        if kind == "Real":
            values = list(r.take(f"={len(refs)}d"))
        elif kind == "String":
            values = [r.text() for _ in refs]
        else:
            values = list(r.take(f"={len(refs)}i"))
            if kind == "Boolean":
                values = [bool(value) for value in values]
        slave.set(kind, refs, values)
    elif op == Op.GET_STATE:
        state = slave.get_state()
        return struct.pack("=I", len(state)) + state
    elif op == Op.SET_STATE:
        slave.set_state(r.blob())
    elif op == Op.STATUS:
        return struct.pack(reply_format(Op.STATUS), slave.last_successful_time(), int(slave.terminated()))
    else:
        raise FmiError(f"the worker got an unknown request {op}", Status.ERROR)
    return b""


def serve(fd: int, instance_name: str, mode: str = "fmi2") -> int:
    """Answer requests on the socket ``fd`` until QUIT or end of file; returns the exit code.
    ``mode`` "fmi3": the FMI 3.0 library (value reference 0 is the independent variable time)."""
    channel = Channel(socket.socket(fileno=fd))
    logs: list[tuple[int, str]] = []
    try:
        slave = FootSlave(instance_name, log=lambda status, category, message: logs.append((status, message)),
                          fmi_version=3 if mode == "fmi3" else 2)
    except ValueError as exc:    # a bad $FOOTENV_FMU_TIMEOUT_S: the instance is refused with its message
        channel.reply(Status.ERROR, [(Status.ERROR, str(exc))])
        return 1
    import footenv

    channel.reply(Status.OK, [], _text(f"footenv {footenv.__version__} in {footenv.__file__}, "
                                       f"Python {sys.version.split()[0]} ({sys.executable})"))
    while True:
        payload = channel.receive()
        if payload is None:
            return 0
        r = _Reader(payload)
        (op,) = r.take("=B")
        if op == Op.QUIT:
            channel.reply(Status.OK, [])
            return 0
        logs.clear()
        try:
            body, status = _handle(slave, op, r), Status.OK
        except FmiError as exc:
            body, status = b"", exc.status
            logs.append((status, str(exc)))
        except Exception as exc:   # a bug in the model or here: report it, keep serving
            body, status = b"", Status.ERROR
            logs.append((status, f"unexpected {type(exc).__name__}: {exc}\n{traceback.format_exc()}"))
        if status == Status.OK and any(level == Status.WARNING for level, _ in logs):
            status = Status.WARNING
        channel.reply(status, list(logs), body)


# What the worker's interpreter needs (checked by the FMU's entry script before any import)
REQUIREMENTS = {"numpy": "numpy>=1.24", "scipy": "scipy>=1.10", "pymunk": "pymunk>=7"}


if __name__ == "__main__":
    os.write(2, b"footenv.fmu.worker is started by the FootProsthesis FMU library, not by hand\n")
    sys.exit(2)
