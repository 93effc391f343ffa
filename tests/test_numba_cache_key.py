"""numba's cache is keyed to the compiled sources' hash, also in a folder the user chose."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import dil_app

ROOT = Path(__file__).resolve().parents[1]
SHOW = "import os, dil_app; print(os.environ['NUMBA_CACHE_DIR']); print(dil_app.CACHE_BASE)"


def run(env_cache: str | None) -> list[str]:
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    if env_cache is not None:
        env["NUMBA_CACHE_DIR"] = env_cache
    env["PYTHONPATH"] = str(ROOT)
    r = subprocess.run([sys.executable, "-c", SHOW], env=env, cwd=ROOT, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    return r.stdout.split()


def test_a_folder_the_user_chose_gets_the_hash_folder_inside_it(tmp_path):
    h = dil_app.compiled_sources_hash()[:16]
    target, base = run(str(tmp_path / "mine"))
    assert Path(target) == tmp_path / "mine" / h
    assert Path(base) == tmp_path / "mine"
    assert Path(target).is_dir()


def test_a_subprocess_keeps_the_keyed_folder_it_inherits(tmp_path):
    h = dil_app.compiled_sources_hash()[:16]
    keyed = tmp_path / "mine" / h
    target, base = run(str(keyed))
    assert Path(target) == keyed  # not mine/<h>/<h>
    assert Path(base) == tmp_path / "mine"


def test_older_hash_folders_are_pruned_and_the_users_own_folders_kept(tmp_path):
    mine = tmp_path / "mine"
    stale = [mine / f"{i:016x}" for i in range(4)]
    for k, d in enumerate(stale):
        d.mkdir(parents=True)
        os.utime(d, (1_000_000 + k, 1_000_000 + k))
    own = mine / "my_other_cache"
    own.mkdir()
    run(str(mine))
    assert [d.exists() for d in stale] == [False, False, True, True]  # the two newest older builds stay
    assert own.exists()


def test_an_edit_of_compiled_code_changes_the_key(tmp_path):
    pkg = tmp_path / "dil_app"
    shutil.copytree(ROOT / "dil_app", pkg, ignore=shutil.ignore_patterns("__pycache__"))
    code = "import dil_app; print(dil_app.compiled_sources_hash())"
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    before = subprocess.run([sys.executable, "-c", code], env=env, cwd=tmp_path, capture_output=True,
                            text=True, timeout=120).stdout.strip()
    kernel = pkg / "driver" / "autopilot_kernel.py"
    kernel.write_text(kernel.read_text() + "\n# an edit\n")
    after = subprocess.run([sys.executable, "-c", code], env=env, cwd=tmp_path, capture_output=True,
                           text=True, timeout=120).stdout.strip()
    assert before and after and before != after
