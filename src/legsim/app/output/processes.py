"""Whether the process that owns a file is still alive, robust to pid reuse: a process is named by
its pid, its start time and its host (``owner_tag``), and only a process alive now under the same
pid, start time and host counts as the owner (``owner_alive``)."""

import hashlib
import os
import socket
import sys
from pathlib import Path


def owner_tag() -> str:
    """``<pid>-<start>-<host>`` of this process: start ticks since boot (Linux; 0 elsewhere) and
    8 hex digits of the host name's hash. No dots: it sits inside dotted file names."""
    return f"{os.getpid()}-{start_ticks(os.getpid()) or 0}-{host_hash()}"


def host_hash() -> str:
    return hashlib.blake2s(socket.gethostname().encode(), digest_size=4).hexdigest()


def owner_alive(pid: int, start: int | None = None, host: str | None = None) -> bool:
    """Whether process ``pid`` may still own what it tagged: True when ``host`` is another
    machine's (nothing can be known about it), when the pid runs and is not a zombie and, where
    both are known, started at ``start`` (a reused pid started later); False otherwise."""
    if host is not None and host != host_hash():
        return True
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process: it exists
        pass
    except OSError:  # e.g. pid out of range
        return False
    state = _proc_stat(pid)
    if state is None:  # no /proc (not Linux) or it just exited: trust kill()
        return True
    if state[0] in "ZX":  # zombie or dead: it will never finish writing
        return False
    return not start or state[1] == start


def start_ticks(pid: int) -> int | None:
    """Start time of process ``pid`` in clock ticks since boot (Linux /proc); None elsewhere."""
    state = _proc_stat(pid)
    return None if state is None else state[1]


def _proc_stat(pid: int) -> tuple[str, int] | None:
    """(state letter, start time [clock ticks since boot]) from /proc/<pid>/stat, or None."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = text[text.rindex(")") + 2:].split()  # after "pid (comm) ": field 3 (state) onwards
    return fields[0], int(fields[19])  # field 22 of proc(5): starttime
