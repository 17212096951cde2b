"""The bridge's transports: one message is a tick's frames (frames.py, each its 4-byte id and
data) or a word (HELLO, END).

- ZmqLink: a ZeroMQ PAIR socket bound at ``tcp://HOST:PORT``; a message is a multipart message,
  one part per frame; a client's disconnect is seen (the socket's monitor).
- SerialLink: a serial line (pyserial: a port such as /dev/ttyUSB0 or a pty); a message is
  ``"LS"``, the number of parts (1 byte), each part as its length (1 byte) and bytes, and a
  checksum (the sum of the bytes after "LS", mod 256); a reader resynchronises on "LS". A closed
  pty is a disconnect; a real port does not say so (its answers stop: deadline misses).

Both take Ctrl-C as a flag their waits return on (the handler is restored on close).
"""

import signal
import time

from legsim.core.errors import LegsimInputError
from legsim.core.optional import require

HELLO, END = b"HELLO", b"END"
POLL_SLICE_S = 0.05  # [s] longest wait between checks for Ctrl-C and disconnects
MAGIC = b"LS"
MAX_PARTS, MAX_PART_BYTES = 255, 255


class Link:
    """What the bridge needs of a transport: send, receive before a deadline, the flags
    ``disconnected`` and ``interrupted``; wait_for(HELLO) and close come with it."""

    def __init__(self):
        self.disconnected = self.interrupted = False
        try:  # Ctrl-C sets a flag the waits look at (only the main thread takes signals)
            self._previous_handler = signal.signal(signal.SIGINT, self._interrupt)
        except ValueError:
            self._previous_handler = None

    def _interrupt(self, signum, frame) -> None:
        self.interrupted = True

    def send(self, parts: list[bytes]) -> None:
        raise NotImplementedError

    def receive(self, deadline: float) -> list[bytes] | None:
        """The next message before ``deadline`` (time.monotonic() [s]); None at the deadline, on
        a disconnect or Ctrl-C."""
        raise NotImplementedError

    def wait_for(self, what: bytes, timeout_s: float) -> bool:
        """Wait for the client's ``what`` (HELLO); False after timeout_s or on Ctrl-C."""
        deadline = time.monotonic() + timeout_s
        while (parts := self.receive(deadline)) is not None:
            if parts[0] == what:
                return True
        return False

    def close(self, goodbye: bool = False) -> None:
        """Say END (``goodbye``, when the client is still there) and let go of the transport."""
        if goodbye and not self.disconnected:
            self._say_end()
        self._release()
        if self._previous_handler is not None:
            signal.signal(signal.SIGINT, self._previous_handler)
            self._previous_handler = None

    def _say_end(self) -> None:
        raise NotImplementedError

    def _release(self) -> None:
        raise NotImplementedError


class ZmqLink(Link):
    """A PAIR socket bound at ``endpoint`` and its disconnect monitor."""

    def __init__(self, endpoint: str):
        zmq = self.zmq = require("zmq", "pyzmq", "bridge", "legsim bridge")
        self.context = zmq.Context()
        self.socket = self.context.socket(zmq.PAIR)
        self.socket.setsockopt(zmq.LINGER, 200)
        self.monitor = None
        try:
            self.socket.bind(endpoint)
        except zmq.ZMQError as err:
            self._release()
            raise LegsimInputError(f"--endpoint {endpoint!r}: cannot bind ({zmq.strerror(err.errno)}); "
                                   "choose a free port") from None  # fmt: skip
        self.monitor = self.socket.get_monitor_socket(zmq.EVENT_DISCONNECTED)
        self.poller = zmq.Poller()
        self.poller.register(self.socket, zmq.POLLIN)
        self.poller.register(self.monitor, zmq.POLLIN)
        super().__init__()

    def send(self, parts: list[bytes]) -> None:
        self.socket.send_multipart(parts, copy=False)

    def receive(self, deadline: float) -> list[bytes] | None:
        while not self.interrupted:
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            events = dict(self.poller.poll(max(1, int(min(left, POLL_SLICE_S) * 1000))))
            if self.monitor in events:
                self.monitor.recv_multipart()
                self.disconnected = True
                return None
            if self.socket in events:
                return self.socket.recv_multipart()
        return None

    def _say_end(self) -> None:
        try:
            self.socket.send(END, self.zmq.NOBLOCK)
        except self.zmq.ZMQError:
            pass

    def _release(self) -> None:
        if self.monitor is not None:
            self.socket.disable_monitor()
            self.monitor.close(0)
            self.monitor = None
        self.socket.close()
        self.context.term()


def pack(parts: list[bytes]) -> bytes:
    """One message on the serial line (the module's framing)."""
    if len(parts) > MAX_PARTS or any(len(p) > MAX_PART_BYTES for p in parts):
        raise ValueError(f"at most {MAX_PARTS} parts of at most {MAX_PART_BYTES} bytes")
    body = bytes([len(parts)]) + b"".join(bytes([len(p)]) + p for p in parts)
    return MAGIC + body + bytes([sum(body) % 256])


class Unpacker:
    """Messages out of a serial byte stream: ``feed(data)`` returns the complete ones; bytes
    before a magic "LS" and messages with a wrong checksum are dropped (``dropped`` counts the
    latter)."""

    def __init__(self):
        self.buffer = bytearray()
        self.dropped = 0

    def feed(self, data: bytes) -> list[list[bytes]]:
        self.buffer += data
        messages = []
        while True:
            start = self.buffer.find(MAGIC)
            if start < 0:
                del self.buffer[:-1]
                return messages
            del self.buffer[:start]
            message, used = self._parse()
            if used == 0:
                return messages  # incomplete: wait for more bytes
            del self.buffer[:used]
            if message is None:
                self.dropped += 1
            else:
                messages.append(message)

    def _parse(self) -> tuple[list[bytes] | None, int]:
        """(message or None when its checksum is wrong, bytes used; 0: incomplete)."""
        buf, at = self.buffer, len(MAGIC)
        if len(buf) <= at:
            return None, 0
        count, at = buf[at], at + 1
        parts = []
        for _ in range(count):
            if len(buf) <= at:
                return None, 0
            size = buf[at]
            if len(buf) < at + 1 + size:
                return None, 0
            parts.append(bytes(buf[at + 1:at + 1 + size]))
            at += 1 + size
        if len(buf) <= at:
            return None, 0
        checksum_ok = sum(buf[len(MAGIC):at]) % 256 == buf[at]
        return (parts if checksum_ok else None), at + 1


class SerialLink(Link):
    """A serial line: ``port`` a pyserial port name or URL at ``baud`` [bit/s], or an open
    pyserial-like object (read(n), write(b), ``timeout``, ``in_waiting``) as ``stream``."""

    def __init__(self, port: str | None, baud: int = 1_000_000, stream=None):
        if stream is None:
            serial = require("serial", "pyserial", "bridge", "legsim bridge --serial")
            try:
                stream = serial.serial_for_url(port, baudrate=baud, timeout=0)
            except (serial.SerialException, ValueError) as err:
                raise LegsimInputError(f"--serial {port!r}: cannot open ({err})") from None
        self.stream, self.unpacker, self.pending = stream, Unpacker(), []
        super().__init__()

    def send(self, parts: list[bytes]) -> None:
        self.stream.write(pack(parts))

    def receive(self, deadline: float) -> list[bytes] | None:
        while not self.pending and not self.interrupted:
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            self.stream.timeout = min(left, POLL_SLICE_S)
            try:
                data = self.stream.read(max(1, self.stream.in_waiting))
            except OSError:  # the other end of a pty closed
                self.disconnected = True
                return None
            self.pending += self.unpacker.feed(data)
        return self.pending.pop(0) if self.pending else None

    def _say_end(self) -> None:
        try:
            self.send([END])
        except OSError:
            pass

    def _release(self) -> None:
        self.stream.close()
