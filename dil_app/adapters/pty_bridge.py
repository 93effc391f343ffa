"""A pseudo-terminal pair joined back to back: a private serial line between two processes of one machine.

``PtyBridge`` opens two pseudo-terminals, keeps their slave ends in raw mode, and copies the
bytes read from one master to the other in a thread of its own. Each process then opens
one slave path (``/dev/pts/N``) with python-can's ``serial`` interface: the car
(``dil maneuver --ecu external --can serial:/dev/pts/N``) on one, ``dil ecu`` on the other,
and CAN frames go from one to the other without leaving the machine (``socat -d -d
pty,raw,echo=0 pty,raw,echo=0`` does the same, where it is installed).

Like a CAN bus with nobody listening, a side whose reader is gone loses what is sent to it:
a write that would block is dropped (and counted), so a dead ECU never blocks the car.

Run on its own, ``python -m dil_app.adapters.pty_bridge`` prints the two paths and joins
them until SIGINT or SIGTERM.

Pseudo-terminals are POSIX (Linux, macOS): ``tty`` is imported when a bridge opens, so the module
imports everywhere, and on Windows opening one is a one-line error that names the equivalent (a
virtual serial-port pair such as com0com, given to both sides as ``serial:COMn``).
"""

from __future__ import annotations

import errno
import os
import select
import threading

from dil_app.errors import DilError


class PtyBridge:
    """Two pseudo-terminals whose masters are joined: bytes written on one slave arrive on the other."""

    def __init__(self) -> None:
        """Open both pairs (raw, no echo) and start copying.

        Raises:
            DilError: The OS has no pseudo-terminals (Windows).
        """
        try:
            import tty
        except ImportError:
            raise DilError("pty bridge: this OS has no pseudo-terminals; join the two sides with a virtual "
                           "serial-port pair (e.g. com0com) as serial:COMn instead") from None
        self._fds: list[int] = []
        self.paths: tuple[str, str]
        self.dropped = 0  # [bytes] written towards a side that did not read them
        masters, paths = [], []
        for _ in range(2):
            m, s = os.openpty()
            tty.setraw(s)  # no echo, no line editing: a byte stream
            os.set_blocking(m, False)
            self._fds += [m, s]  # the slave stays open here: its raw mode holds, and a side may reopen it
            masters.append(m)
            paths.append(os.ttyname(s))
        self._masters = masters
        self.paths = (paths[0], paths[1])
        self._stop_r, self._stop_w = os.pipe()
        self._thread = threading.Thread(target=self._copy, name="pty-bridge", daemon=True)
        self._thread.start()

    def _copy(self) -> None:
        a, b = self._masters
        other = {a: b, b: a}
        while True:
            ready = select.select([a, b, self._stop_r], [], [])[0]
            if self._stop_r in ready:
                return
            for fd in ready:
                try:
                    data = os.read(fd, 65536)
                except OSError as e:
                    if e.errno in (errno.EAGAIN, errno.EIO):
                        continue
                    raise
                try:
                    n = os.write(other[fd], data)
                except BlockingIOError:
                    n = 0
                self.dropped += len(data) - n

    def close(self) -> None:
        """Stop copying and close both pairs (idempotent)."""
        if not self._fds:
            return
        os.write(self._stop_w, b"x")
        self._thread.join(5.0)
        for fd in (*self._fds, self._stop_r, self._stop_w):
            os.close(fd)
        self._fds = []

    def __enter__(self) -> PtyBridge:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def main() -> int:
    """Print the two paths, join them until SIGINT / SIGTERM."""
    import signal

    done = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: done.set())
    with PtyBridge() as bridge:
        print(f"{bridge.paths[0]} {bridge.paths[1]}", flush=True)
        while not done.wait(0.5):
            pass
    return 0


if __name__ == "__main__":
    raise SystemExit(main())


__all__ = ["PtyBridge", "main"]
