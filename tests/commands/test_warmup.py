"""dil warmup: every kernel compiled ahead of time, a stamp that makes the second run one line."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from dil_app.cli import COMMANDS
from dil_app.commands import jit_notice, warmup

ROOT = Path(__file__).resolve().parents[2]


def _fake_cache(where: Path) -> None:
    (where / "vehicle_0123").mkdir(parents=True)
    (where / "vehicle_0123" / "model.run-1190.py311.nbi").write_bytes(b"index")
    (where / "vehicle_0123" / "model.run-1190.py311.1.nbc").write_bytes(b"code")


def test_a_stamp_holds_only_while_the_sources_and_every_index_are_as_stamped(tmp_path):
    _fake_cache(tmp_path)
    assert not warmup.warm(tmp_path)  # no stamp: never warmed up here
    stamp = {"sources": warmup._sources_hash(), "indexes": warmup._indexes(tmp_path)}
    (tmp_path / warmup.STAMP).write_text(json.dumps(stamp))
    assert list(stamp["indexes"]) == ["vehicle_0123/model.run-1190.py311.nbi"]
    assert warmup.warm(tmp_path)
    index = tmp_path / "vehicle_0123" / "model.run-1190.py311.nbi"
    index.write_bytes(b"index, rewritten by a recompile")
    assert not warmup.warm(tmp_path)  # an index changed: something compiled since
    (tmp_path / warmup.STAMP).write_text(json.dumps({**stamp, "indexes": warmup._indexes(tmp_path)}))
    assert warmup.warm(tmp_path)
    index.unlink()
    assert not warmup.warm(tmp_path)  # an index gone (a pruned cache)
    (tmp_path / warmup.STAMP).write_text(json.dumps({"sources": "another build", "indexes": {}}))
    assert not warmup.warm(tmp_path)


def test_the_jobs_cover_every_compiled_controller_and_both_estimators():
    from dil_app.ecu.controllers import CONTROLLERS
    from dil_app.ecu.kernel_host import _CONTROLLERS

    compiled = {name for name, cls in CONTROLLERS.items() if cls in _CONTROLLERS}
    asked = {j.argv[j.argv.index("--controller") + 1] for j in warmup.JOBS if "--controller" in j.argv}
    assert compiled <= asked
    svc = [j.argv for j in warmup.JOBS if j.command == "maneuver" and "svc" in j.argv]
    assert any("net" in a for a in svc) and any("--estimator" not in a for a in svc)
    assert {"maneuver", "autopilot", "drive", "sim"} <= {j.command for j in warmup.JOBS}
    assert "warmup" in {c.name for c in COMMANDS}


def _dil(args: list[str], cache: Path, notice: bool = False) -> subprocess.CompletedProcess:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "PYTHONPATH": str(ROOT)}
    env.pop("DIL_COMPILE_NOTICE", None)
    if notice:
        env["DIL_COMPILE_NOTICE"] = "1"
    return subprocess.run([sys.executable, "-m", "dil_app.cli", *args], capture_output=True, text=True,
                          env=env, cwd=cache.parent)


def _cache_files(cache: Path) -> dict[str, tuple[int, int]]:
    # dil_app keys the folder it is given by the sources' hash: cache/<hash>/<module folder>/<file>
    return {f"{p.parent.name}/{p.name}": (p.stat().st_size, p.stat().st_mtime_ns)
            for p in cache.glob("*/*/*.nb[ic]")}


@pytest.mark.slow
@pytest.mark.timeout(1800)  # a cold compile of every kernel: 4 min at load 9 on 2 cores; a hang guard, not a bound
def test_after_warmup_a_maneuver_compiles_nothing_and_a_second_warmup_is_one_line(tmp_path):
    cache = tmp_path / "numba"
    first = _dil(["warmup"], cache)
    assert first.returncode == 0, first.stderr
    lines = first.stdout.splitlines()
    n = len(warmup.JOBS)
    assert lines[0].startswith("warmup: compiling every kernel the commands reach")
    assert any(line.startswith(f"[{n} of {n}]") for line in lines) and lines[-1].startswith("warmup: done:")
    # the first job is a cold maneuver: exactly the kernels the notice counts for dil maneuver
    job1 = lines[lines.index(f"[ 1 of {n}] {warmup.JOBS[0].what}") + 1:]
    job1 = job1[:next(i for i, line in enumerate(job1) if "kernels compiled" in line)]
    assert [line.split()[-3] for line in job1] == list(jit_notice.KERNELS["maneuver"])
    files = _cache_files(cache)
    assert any(name.startswith("ecu_") for name in files) and any("fastloop.run_blocks" in f for f in files)

    m = _dil(["maneuver", "lane_change_left", "--controller", "ytdc", "--no-record"], cache, notice=True)
    assert m.returncode == 0, m.stderr
    assert "peak body slip angle" in m.stdout
    assert "compil" not in m.stderr  # the notice fires on a compile only
    assert _cache_files(cache) == files  # and numba wrote nothing

    second = _dil(["warmup"], cache)
    assert second.returncode == 0 and second.stderr == ""
    assert second.stdout.splitlines() == [second.stdout.strip()]
    assert second.stdout.startswith("warmup: everything is already compiled")
    assert _cache_files(cache) == files
