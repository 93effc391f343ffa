"""The one guarded open every file reader of :mod:`dil_app.config` goes through.

A user may name anything as an input: a named pipe or a terminal (an ordinary ``open`` and
``read`` would wait for a writer for ever), a folder, a device, a multi-gigabyte file, a
name longer than the file system allows, a file in Latin-1. :func:`read_bytes` refuses each
before it can block or exhaust memory, with one :class:`~dil_app.errors.ConfigError` naming
the file:

* only regular files are read: the path is checked with ``os.stat`` before it is opened,
  the file is opened non-blocking and checked again with ``fstat`` (a pipe swapped in
  between is caught too);
* at most :data:`MAX_BYTES` are read (the biggest shipped text file is 22 kB);
* every ``OSError`` (file name too long, permission denied, not a folder on the way, ...)
  is one line with the system's words.

:func:`read_text` also decodes strictly as UTF-8 (a byte-order mark is allowed), naming the
line, column and byte offset of the first byte that is not. :func:`exists` is
``Path.exists`` that answers False for a name the system cannot even look up (too long),
so that name lookups fall through to the read and its one-line error.
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

from dil_app.errors import ConfigError
from dil_app.proc import read_flags

#: Largest file read [bytes]: 4 MiB, about 200 times the biggest shipped text file (22 kB).
#: PyYAML's pure-Python parser reads ~0.1 MB/s on a loaded 2-core machine, so a file at the
#: cap still parses in well under a minute; anything bigger is not a hand-written input.
MAX_BYTES = 4 * 1024 * 1024

_KINDS = (
    (stat.S_ISDIR, "is a folder, not a file"),
    (stat.S_ISFIFO, "is a named pipe, not a regular file (it would wait for a writer)"),
    (stat.S_ISCHR, "is a character device, not a regular file"),
    (stat.S_ISBLK, "is a block device, not a regular file"),
    (stat.S_ISSOCK, "is a socket, not a regular file"),
)


def _os_error(path: Path, e: OSError) -> ConfigError:
    if e.errno == errno.ENOENT:
        return ConfigError(str(path), None, "file not found")
    if e.errno == errno.ENAMETOOLONG:
        return ConfigError(_short(path), None, "file name too long for the file system")
    return ConfigError(_short(path), None, f"cannot read: {e.strerror or e}")


def _short(path: Path, limit: int = 120) -> str:
    """The path as text, its middle elided beyond ``limit`` characters (a 5000-character name)."""
    s = str(path)
    return s if len(s) <= limit else f"{s[:limit // 2]}...{s[-limit // 2:]}"


def _check_kind(path: Path, mode: int) -> None:
    for test, what in _KINDS:
        if test(mode):
            raise ConfigError(str(path), None, what)
    if not stat.S_ISREG(mode):
        raise ConfigError(str(path), None, "is not a regular file")


def read_bytes(path: str | Path, limit: int = MAX_BYTES) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes; anything else is one ConfigError.

    Args:
        path: The file.
        limit: The largest size accepted [bytes].

    Returns:
        The file's bytes.

    Raises:
        ConfigError: No such file, not a regular file (a pipe, a device, a folder), too big,
            or unreadable (the system's reason, e.g. file name too long), naming the file.
    """
    p = Path(path)
    try:
        _check_kind(p, os.stat(p).st_mode)
        fd = os.open(p, read_flags())  # never blocks on a FIFO; binary on Windows (dil_app.proc)
    except OSError as e:
        raise _os_error(p, e) from None
    except ValueError:  # an embedded NUL byte (a name from a file: base: "a\0b")
        raise ConfigError(repr(str(p)), None, "a file name may not hold a NUL byte") from None
    try:
        st = os.fstat(fd)
        _check_kind(p, st.st_mode)  # replaced by a pipe since the stat
        if st.st_size > limit:
            raise ConfigError(str(p), None, f"is {st.st_size / 2**20:.1f} MiB; an input file may be at most "
                                            f"{limit / 2**20:.0f} MiB")
        with os.fdopen(fd, "rb", closefd=True) as f:
            fd = -1
            data = f.read(limit + 1)
    except OSError as e:
        raise _os_error(p, e) from None
    finally:
        if fd >= 0:
            os.close(fd)
    if len(data) > limit:  # grew since the fstat
        raise ConfigError(str(p), None, f"is over {limit / 2**20:.0f} MiB; an input file may be at most that")
    return data


def decode_utf8(data: bytes, file: str) -> str:
    """``data`` decoded as UTF-8 (a leading byte-order mark dropped), or one ConfigError saying where not.

    Args:
        data: The file's bytes.
        file: The file's name, for the error.

    Returns:
        The text.

    Raises:
        ConfigError: A byte that is not UTF-8, with its line, column and offset.
    """
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        col = e.start - (data.rfind(b"\n", 0, e.start) + 1) + 1
        raise ConfigError(file, None, f"not UTF-8 text: byte 0x{data[e.start]:02x} at line {line}, column {col} "
                                      f"(offset {e.start}); save the file as UTF-8") from None


def read_text(path: str | Path, limit: int = MAX_BYTES) -> tuple[str, bytes]:
    """A regular file's text, strictly UTF-8, and its bytes (for its hash).

    Args:
        path: The file.
        limit: The largest size accepted [bytes].

    Returns:
        ``(text, bytes)``.

    Raises:
        ConfigError: As :func:`read_bytes`, or a byte that is not UTF-8.
    """
    data = read_bytes(path, limit)
    return decode_utf8(data, str(path)), data


def exists(path: str | Path) -> bool:
    """``Path.exists``, False for a name the system refuses to look up (too long, ...).

    Args:
        path: The path.

    Returns:
        Whether something is there.
    """
    try:
        return Path(path).exists()
    except (OSError, ValueError):  # ENAMETOOLONG; ValueError: an embedded NUL byte
        return False


__all__ = ["MAX_BYTES", "decode_utf8", "exists", "read_bytes", "read_text"]
