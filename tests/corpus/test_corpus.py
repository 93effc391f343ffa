"""The bad-input corpus: every case of ``cases.yaml`` run through ``dil`` in this process.

Each case is a command line over a small hostile or nonsense file of this folder (or one made
at test time: a named pipe, a name too long for the file system). Each must be refused the
way the project's rule says: exit status 2 (our errors), stderr exactly one line that names
the file and the field (the case's ``says``), no traceback, within the time guard (a pipe or
an alias bomb used to hang), and every file of a run folder or table the case names in
``keep`` byte for byte as it was (nothing recorded is lost).

Placeholders in ``args``: ``{corpus}`` this folder, ``{tmp}`` the test's temporary folder,
``{root}`` the repository. ``fifo: NAME`` makes a named pipe ``{tmp}/NAME``; ``copy`` copies
files (``[from, to]``) before the run; ``keep`` lists the files that must not change.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import signal
from pathlib import Path

import pytest
import yaml

from dil_app import cli

CORPUS = Path(__file__).resolve().parent
ROOT = CORPUS.parents[1]
CASES = yaml.safe_load((CORPUS / "cases.yaml").read_text(encoding="utf-8"))
GUARD_S = 120  # [s] a refused input takes well under a second; a hang is what this catches


class _Hang(Exception):
    pass


def _expand(text: str, tmp: Path) -> str:
    return text.replace("{corpus}", str(CORPUS)).replace("{tmp}", str(tmp)).replace("{root}", str(ROOT))


def _digest(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def test_corpus_is_well_formed():
    ids = [c["id"] for c in CASES]
    assert len(ids) == len(set(ids)), "case ids must be unique"
    assert len(CASES) >= 60
    used = {Path(a).name for c in CASES for a in c["args"] if "{corpus}/" in a}
    used |= {Path(p).name for c in CASES for p in (c.get("copy") or [[None, None]])[0][:1] if p}
    data = {p.name for p in CORPUS.iterdir() if p.is_file() and p.suffix in (".yaml", ".tir", ".csv")}
    data -= {"cases.yaml"}
    # every data file is a case (or a file a case's vehicle names: a .tir)
    named_by_vehicles = {"tir_pdy1_1e300.tir", "tir_fnomin_1e300.tir", "tir_bad_number.tir"}
    assert data - used - named_by_vehicles == set()
    for c in CASES:
        assert c.get("says"), f"{c['id']}: says must name the file and the field"


@pytest.mark.parametrize("case", CASES, ids=[c["id"] for c in CASES])
def test_bad_input_is_refused_in_one_line(case, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)  # a command that writes by default (runs/) writes here
    if case.get("fifo"):
        os.mkfifo(tmp_path / case["fifo"])
    for src, dst in case.get("copy", []):
        d = Path(_expand(dst, tmp_path))
        d.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(_expand(src, tmp_path), d)
    keep = {p: _digest(Path(p)) for p in (_expand(k, tmp_path) for k in case.get("keep", []))}
    args = [_expand(a, tmp_path) for a in case["args"]]

    def hang(signum, frame):
        raise _Hang
    old = signal.signal(signal.SIGALRM, hang)
    signal.alarm(GUARD_S)
    try:
        status = cli.main(args)
    except _Hang:
        pytest.fail(f"no answer within {GUARD_S} s (a hang): dil {' '.join(args)}")
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert status == case.get("exit", 2), err
    assert "Traceback" not in err
    assert len(lines) == 1, f"stderr must be one line, got {len(lines)}:\n{err[:2000]}"
    line = lines[0]
    assert line.startswith("dil: error: "), line
    for s in case["says"]:
        assert _expand(s, tmp_path) in line, f"{s!r} not in: {line}"
    assert len(line) <= case.get("max_chars", 1000), f"{len(line)} characters: {line[:300]}..."
    for p, d in keep.items():
        assert Path(p).exists() and _digest(Path(p)) == d, f"{p} changed or went away"
