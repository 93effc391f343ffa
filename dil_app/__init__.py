"""dil-app: a driver-in-the-loop simulator of an AWD Formula SAE car and its AWD controller."""

from __future__ import annotations

__version__ = "0.1.0"


_FOLDED_IN = ("ecu/contract.py", "ecu/kernel_layout.py", "ecu/kernel_indices.py")
CACHE_BASE = None  # the folder of the per-source-hash numba caches when dil_app chose it (else None)


def compiled_sources_hash() -> str:
    """A sha256 of the compiled code and what it folds in (hex).

    Every module that uses numba and the modules whose constants the kernels import (the
    vehicle package with the tyre index, the ECU contract); not the commands, which compile
    nothing (their compile notice and ``dil warmup`` only listen to numba).
    """
    import hashlib
    from pathlib import Path

    root = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for p in sorted(root.rglob("*.py")):
        text = p.read_bytes()
        rel = p.relative_to(root).as_posix()
        if rel.startswith("commands/"):
            continue
        if b"from numba" in text or b"import numba" in text or rel.startswith("vehicle/") or rel in _FOLDED_IN:
            h.update(rel.encode())
            h.update(text)
    return h.hexdigest()


def _is_hash_name(name: str) -> bool:
    """Whether a folder name is one of the hash folders this module makes (16 hex digits)."""
    return len(name) == 16 and all(c in "0123456789abcdef" for c in name)


def _numba_cache_dir() -> None:
    """Key numba's on-disk cache to a hash of the package's sources.

    numba invalidates a cached function only when its own file changes, but the
    compiled model folds in index constants from other modules (``layout.py``):
    a stale cache would run with stale indices. One cache folder per source hash
    makes every edit of compiled code (or of what it folds in) recompile once, while
    edits elsewhere (the CLI, the viewer, recording) reuse the cache; old folders are pruned.

    A ``NUMBA_CACHE_DIR`` the user set is the base instead of ``~/.cache/dil-app/numba``: the
    hash folder goes inside it, because numba alone would load a stale block loop after an edit of
    a kernel it calls in another file (seen in development: the autopilot's kernel changed, the
    block loop in ``runtime/fastloop.py`` did not, and the old loop ran). A folder already named
    by the hash (what this sets for subprocesses) is kept as it is.
    """
    import os
    import shutil
    import sys
    from pathlib import Path

    h = compiled_sources_hash()
    chosen = os.environ.get("NUMBA_CACHE_DIR")
    if chosen and Path(chosen).name == h[:16]:
        base = Path(chosen).parent  # already keyed (a subprocess of a dil_app process)
    elif chosen:
        base = Path(chosen)  # the user's folder: keyed inside it
    else:
        base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "dil-app" / "numba"
    target = base / h[:16]
    try:
        target.mkdir(parents=True, exist_ok=True)
        old = sorted((d for d in base.iterdir() if d != target and d.is_dir() and _is_hash_name(d.name)),
                     key=lambda d: d.stat().st_mtime)
        for d in old[:-2]:  # keep two older builds (switching branches)
            shutil.rmtree(d, ignore_errors=True)
    except OSError:
        return  # read-only home (or the user's folder): numba falls back to __pycache__ (or theirs)
    # numba reads it when first imported (not here: `dil --help` need not load it); subprocesses
    # (tests, pools) share it
    os.environ["NUMBA_CACHE_DIR"] = str(target)
    global CACHE_BASE
    CACHE_BASE = str(base)  # what outlives an update (commands/jit_notice.py keeps compile times there)
    numba = sys.modules.get("numba")
    if numba is not None:  # imported before dil_app: its configuration is already read
        numba.config.CACHE_DIR = str(target)


_numba_cache_dir()
