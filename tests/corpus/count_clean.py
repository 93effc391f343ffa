"""Count the corpus cases a code tree handles cleanly (the "before" figure of issue 15).

    python tests/corpus/count_clean.py CODE_ROOT [CASE_ID ...]

runs every case of ``cases.yaml`` against the package at ``CODE_ROOT`` (first on
``PYTHONPATH``), each in a subprocess of its own with a timeout (a hang is counted, not
waited on) and a 3 GiB address-space cap (an alias bomb or a 7 TiB numpy array fails instead
of swapping), and judges it as ``test_corpus.py`` does: exit status, one line, ``says``,
``max_chars``, ``keep``. Not a test: pytest does not collect it.
"""

from __future__ import annotations

import hashlib
import os
import resource
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

CORPUS = Path(__file__).resolve().parent
ROOT = CORPUS.parents[1]
TIMEOUT_S = int(os.environ.get("CASE_TIMEOUT", "30"))


def _cap_memory() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))


def _digest(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def judge(case: dict, code: str) -> tuple[bool, str]:
    """Run one case against the package at ``code``: (clean, what it printed last)."""
    tmp = Path(tempfile.mkdtemp(prefix="corpus_"))
    try:
        def ex(s: str) -> str:
            return s.replace("{corpus}", str(CORPUS)).replace("{tmp}", str(tmp)).replace("{root}", str(ROOT))
        if case.get("fifo"):
            os.mkfifo(tmp / case["fifo"])
        for src, dst in case.get("copy", []):
            Path(ex(dst)).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(ex(src), ex(dst))
        keep = {Path(ex(k)): _digest(Path(ex(k))) for k in case.get("keep", [])}
        env = dict(os.environ, PYTHONPATH=code)
        try:
            r = subprocess.run([sys.executable, "-m", "dil_app.cli", *map(ex, case["args"])], capture_output=True,
                               text=True, cwd=tmp, timeout=TIMEOUT_S, env=env, preexec_fn=_cap_memory)
            status, err = r.returncode, r.stderr
        except subprocess.TimeoutExpired:
            status, err = f"no answer in {TIMEOUT_S} s", ""
        lines = err.splitlines()
        clean = (status == case.get("exit", 2) and len(lines) == 1 and "Traceback" not in err
                 and lines[0].startswith("dil: error: ") and all(ex(s) in lines[0] for s in case["says"])
                 and len(lines[0]) <= case.get("max_chars", 1000)
                 and all(p.exists() and _digest(p) == d for p, d in keep.items()))
        return clean, f"status {status}, {len(lines)} lines: {lines[-1][:200] if lines else ''}"
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def main(argv: list[str]) -> int:
    """Judge the cases (all, or those named) and print one line each and the count."""
    code, only = argv[0], set(argv[1:])
    cases = [c for c in yaml.safe_load((CORPUS / "cases.yaml").read_text(encoding="utf-8"))
             if not only or c["id"] in only]
    n_clean = 0
    for c in cases:
        clean, said = judge(c, code)
        n_clean += clean
        print(f"{'clean' if clean else 'NOT  '} {c['id']:32s} {said}", flush=True)
    print(f"clean {n_clean} of {len(cases)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
