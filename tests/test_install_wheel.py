"""dil-app as a real package: the shipped data inside the wheel and the sdist, found by dil_app.shipped.

The quick tests check the build configuration against the checkout (every package folder listed,
the data folders mapped) and where :mod:`dil_app.shipped` looks. The slow one does what a new user
does: builds the sdist, the wheel from the sdist (as ``python -m build`` does), installs the wheel
into a fresh virtual environment outside the checkout and runs ``dil`` from an empty folder.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import sysconfig
import tarfile
import time
import zipfile
from pathlib import Path

import pytest

from dil_app import shipped

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: import-linter's own TOML reader
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
TOP_LEVEL = ("pyproject.toml", "README.md", "dil_app", "vehicles", "tracks", "sounds")  # what a build needs


def _setuptools() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]


def _package_folders() -> set[str]:
    """Every folder holding files in dil_app/ and in the data folders, as the package it is in a wheel."""
    out = set()
    for top, prefix in [("dil_app", ()), *((f, ("dil_app", shipped.IN_PACKAGE)) for f in shipped.FOLDERS)]:
        for d in [ROOT / top, *(ROOT / top).rglob("*")]:
            if d.is_dir() and d.name != "__pycache__" and any(f.is_file() for f in d.iterdir()):
                out.add(".".join((*prefix, *d.relative_to(ROOT).parts)))
    return out


def test_the_package_list_names_every_package_folder():
    """The packages are listed in pyproject.toml (a find cannot add the mapped data): none may be left out."""
    listed = set(_setuptools()["packages"])
    assert {f"dil_app.{shipped.IN_PACKAGE}.{f}" for f in shipped.FOLDERS} <= listed
    assert listed == _package_folders(), "add the new folder to [tool.setuptools] packages"


def test_the_shipped_folders_are_mapped_into_the_package_with_everything_in_them():
    cfg = _setuptools()
    for f in shipped.FOLDERS:
        pkg = f"dil_app.{shipped.IN_PACKAGE}.{f}"
        assert cfg["package-dir"][pkg] == f
        assert cfg["package-data"][pkg] == ["**/*"]  # the sub-folders too (ecu, can, tires, maneuvers, ...)
        assert (ROOT / f).is_dir()


def test_in_a_checkout_the_shipped_folders_are_the_top_level_ones():
    assert shipped.root() == ROOT
    assert shipped.folder("vehicles") == ROOT / "vehicles"
    assert shipped.folder("tracks/maneuvers") == ROOT / "tracks" / "maneuvers"
    assert shipped.package_dir() == ROOT / "dil_app"
    assert shipped.relative(ROOT / "vehicles" / "fs_racecar.yaml") == "vehicles/fs_racecar.yaml"
    assert shipped.relative(ROOT / "tests" / "conftest.py") == str(ROOT / "tests" / "conftest.py")
    for bad in ("runs", "../vehicles", "tracks/../../x", ""):
        with pytest.raises(ValueError, match="not a shipped folder"):
            shipped.folder(bad)


def test_installed_the_shipped_folders_are_inside_the_package(tmp_path, monkeypatch):
    """A wheel's layout: dil_app/_shipped/vehicles ... wins over anything beside the package."""
    pkg = tmp_path / "site-packages" / "dil_app"
    for f in shipped.FOLDERS:
        (pkg / shipped.IN_PACKAGE / f).mkdir(parents=True)
        (tmp_path / "site-packages" / f).mkdir()  # a stray top-level folder of another project
    monkeypatch.setattr(shipped, "package_dir", lambda: pkg)
    root = shipped.root.__wrapped__()  # uncached: the patched package folder
    assert root == pkg / shipped.IN_PACKAGE
    monkeypatch.setattr(shipped, "root", lambda: root)
    assert shipped.folder("sounds") == pkg / "_shipped" / "sounds"
    assert shipped.relative(pkg / "_shipped" / "vehicles" / "tires" / "x.tir") == "vehicles/tires/x.tir"
    assert shipped.is_shipped(pkg / "_shipped" / "tracks" / "new.csv")
    assert shipped.is_shipped(pkg / "cli.py")
    assert not shipped.is_shipped(tmp_path / "site-packages" / "vehicles" / "x.yaml")


def test_is_shipped_follows_symlinks(tmp_path):
    os.symlink(ROOT / "tracks", tmp_path / "t")
    assert shipped.is_shipped(tmp_path / "t" / "claims.yaml")
    assert shipped.is_shipped(ROOT / "dil_app" / "adapters" / "presets" / "g25.yaml")
    assert not shipped.is_shipped(tmp_path / "claims.yaml")
    assert not shipped.is_shipped(ROOT / "tests" / "data")


def test_no_module_finds_data_relative_to_its_own_file():
    """Data is found through dil_app.shipped only: ``parents[...]`` of ``__file__`` breaks in a wheel."""
    offenders = []
    for p in sorted((ROOT / "dil_app").rglob("*.py")):
        for n, line in enumerate(p.read_text().splitlines(), 1):
            if "__file__" in line and re.search(r"parents\[\d\]|\.parent\.parent", line):
                offenders.append(f"{p.relative_to(ROOT)}:{n}: {line.strip()}")
    assert not offenders, "\n".join(offenders)


# ----------------------------------------------------------------------------- the real install


def _run(cmd: list[str], cwd: Path, env: dict[str, str], timeout: float = 900) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout, check=False)


def _copy_sources(dest: Path) -> None:
    """The files a build reads (the design card's top level but the tests), without caches or outputs."""
    import shutil

    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info", "build", "runs")
    for name in TOP_LEVEL:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dest / name, ignore=ignore)
        else:
            shutil.copy2(src, dest / name)


def _build(hook: str, source: Path, out: Path) -> Path:
    """A PEP 517 hook of setuptools in ``source`` (what ``python -m build --no-isolation`` calls)."""
    code = f"import sys; from setuptools import build_meta as b; print(b.{hook}(sys.argv[1]))"
    r = _run([sys.executable, "-c", code, str(out)], source, {**os.environ, "PYTHONPATH": ""}, timeout=300)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return out / r.stdout.strip().splitlines()[-1]


def _figures(stdout: str) -> dict[str, str]:
    """``dil maneuver``'s figures, by name (the lines from the peak body slip angle to lost control)."""
    rows = [re.split(r"\s{2,}", line.strip(), maxsplit=1) for line in stdout.splitlines()]
    names = [r[0] for r in rows]
    start = names.index("peak body slip angle") if "peak body slip angle" in names else len(rows)
    return {r[0]: r[1] for r in rows[start:] if len(r) == 2 and not r[0].startswith("recorded")}


def _files(folder: Path) -> set[Path]:
    return {p for p in folder.rglob("*") if p.is_file() and "__pycache__" not in p.parts}


@pytest.mark.slow
# its own bound: a fresh install compiles every kernel from a cold numba cache (the cache is keyed to
# the source files' paths, new in each tmp_path): 248-456 s measured at load 6.5-11.6 on 2 cores
@pytest.mark.timeout(1800)
def test_the_wheel_installs_outside_the_checkout_and_runs_from_an_empty_folder(tmp_path):
    t0 = time.monotonic()
    src, dist = tmp_path / "src", tmp_path / "dist"
    src.mkdir()
    dist.mkdir()
    _copy_sources(src)

    # the sdist carries the top-level data folders; the wheel is built from the unpacked sdist
    sdist = _build("build_sdist", src, dist)
    with tarfile.open(sdist) as tar:
        names = set(tar.getnames())
        tar.extractall(tmp_path / "unpacked", filter="data")
    top = sdist.name.removesuffix(".tar.gz")
    for f in ("vehicles/fs_racecar.yaml", "vehicles/tires/fsae_20x7-13.tir", "vehicles/ecu/controllers.yaml",
              "tracks/autocross_2007.yaml", "tracks/maneuvers/step_steer_left.yaml", "sounds/gsxr600.yaml"):
        assert f"{top}/{f}" in names, f
    wheel = _build("build_wheel", tmp_path / "unpacked" / top, dist)
    with zipfile.ZipFile(wheel) as z:
        inside = set(z.namelist())
    for f in (ROOT / "vehicles", ROOT / "tracks", ROOT / "sounds"):  # every shipped file, in the package
        for p in _files(f):
            assert f"dil_app/_shipped/{p.relative_to(ROOT).as_posix()}" in inside, p
    assert "dil_app/adapters/presets/g25.yaml" in inside and "dil_app/analysis/vendor/uplot/LICENSE" in inside
    print(f"\nwheel {wheel.name}: {wheel.stat().st_size / 1e6:.2f} MB; sdist {sdist.name}: "
          f"{sdist.stat().st_size / 1e6:.2f} MB")

    # a fresh venv that sees the running venv's dependencies, not the project: a plain path line in
    # a .pth (that folder's own .pth hooks, an editable install's finder among them, do not run)
    venv = tmp_path / "venv"
    r = _run([sys.executable, "-m", "venv", "--without-pip", str(venv)], tmp_path, dict(os.environ))
    assert r.returncode == 0, r.stderr
    py = venv / "bin" / "python"
    site = Path(_run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], tmp_path,
                     dict(os.environ)).stdout.strip())
    (site / "_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env.update(NUMBA_CACHE_DIR=str(tmp_path / "numba"), MPLCONFIGDIR=str(tmp_path / "mpl"),
               PATH=f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}")
    r = _run([sys.executable, "-m", "pip", "--python", str(py), "install", "--no-deps", "--no-index", "-q",
              str(wheel)], tmp_path, env)
    assert r.returncode == 0, r.stdout + r.stderr
    installed = _files(site / "dil_app")

    user = tmp_path / "user"
    user.mkdir()
    r = _run([str(py), "-c", "import dil_app, dil_app.shipped as s; print(dil_app.__file__); print(s.root())"], user, env)
    assert r.returncode == 0, r.stderr
    where, root = (Path(x) for x in r.stdout.split())
    assert where == site / "dil_app" / "__init__.py"  # the installed package, not the checkout
    assert not where.is_relative_to(ROOT)
    assert root == site / "dil_app" / "_shipped"
    dil = str(venv / "bin" / "dil")
    stages = {"build and install": time.monotonic() - t0}

    def timed(args: list[str]) -> subprocess.CompletedProcess:
        t1 = time.monotonic()
        r = _run([dil, *args], user, env)
        stages[" ".join(args)] = time.monotonic() - t1
        return r

    r = timed(["check"])
    assert r.returncode == 0, r.stderr
    for car in ("fs_racecar", "fs_racecar_passive", "fs_racecar_rwd"):
        assert f"{root / 'vehicles' / car}.yaml: ok" in r.stdout, r.stdout
    assert f"tire {root / 'vehicles' / 'tires' / 'fsae_20x7-13.tir'}" in r.stdout  # relative to the file, inside

    r = timed(["autopilot", "--laps", "1", "--no-record"])
    assert r.returncode == 0, r.stdout + r.stderr
    m = re.search(r"^lap +1 +([0-9.]+) s", r.stdout, re.M)
    assert m, r.stdout
    assert 60.0 < float(m.group(1)) < 120.0  # a first lap of the 1146 m autocross (the thesis's: 73.9 s)
    assert "FSAE autocross 2007" in r.stdout and "best lap" in r.stdout

    r = timed(["maneuver", "step_steer_left"])
    assert r.returncode == 0, r.stdout + r.stderr
    figures = _figures(r.stdout)
    assert "peak body slip angle" in figures and "peak lateral accel." in figures, r.stdout
    # the same figures as the checkout's package (runs are bit-identical), recorded in the user's runs/
    ref = _run([sys.executable, "-m", "dil_app.cli", "maneuver", "step_steer_left", "--no-record"], tmp_path,
               {**os.environ, "PYTHONPATH": str(ROOT)})
    assert ref.returncode == 0, ref.stderr
    assert figures == _figures(ref.stdout)
    m = re.search(r"recorded \(MDF4\) -> (runs/maneuver_fs_racecar_step_steer_left_\S+)/", r.stdout)
    assert m and list((user / m.group(1)).glob("*.mf4")), r.stdout

    # outputs go to the folder the user is in; the package refuses to be written
    r = timed(["sim"])
    assert r.returncode == 0, r.stdout + r.stderr
    assert (user / "runs" / "sim.csv").stat().st_size > 0
    r = _run([dil, "sim", "--out", str(root / "tracks" / "x.csv")], user, env)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "inside the shipped tracks/ folder" in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert _files(site / "dil_app") == installed  # nothing written into site-packages
    print(f"install test: {time.monotonic() - t0:.0f} s wall ("
          + ", ".join(f"{k} {v:.0f} s" for k, v in stages.items()) + f"; load {os.getloadavg()[0]:.1f})")


def test_every_default_output_is_relative_to_the_folder_the_user_is_in():
    """Runs, tables and reports go to the cwd's runs/ (or a name in the cwd), never into the package."""
    import argparse

    from dil_app.cli import COMMANDS, command_module

    outputs = {"out", "record", "csv", "plot", "json", "ld"}
    seen = {}
    for c in COMMANDS:
        parser = argparse.ArgumentParser()
        command_module(c.name).add_arguments(parser)
        for a in parser._actions:
            if a.dest in outputs and isinstance(a.default, str) and a.default:
                seen[f"{c.name} --{a.dest}"] = a.default
    assert {"sim --out", "drive --record", "study --out", "validate --out", "compare --out"} <= set(seen), seen
    for option, default in seen.items():
        assert not Path(default).is_absolute() and ".." not in Path(default).parts, (option, default)
        assert Path(default).parts[0] == "runs" or len(Path(default).parts) == 1, (option, default)
        assert not shipped.is_shipped(Path.cwd() / default), (option, default)
