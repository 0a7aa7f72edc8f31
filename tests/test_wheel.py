"""``pip install`` of a built wheel, once: the wheel alone (no source tree) runs
``dualrotor run`` on a study it ships.

The wheel is built from a copy of the sources without build isolation (no network),
installed with ``--no-deps`` into a fresh virtual environment that sees the project
environment's dependencies through a ``.pth`` file, and run from an empty folder, so
that nothing of the source tree can be imported by accident.
"""

import pathlib
import shutil
import subprocess
import sys
import sysconfig

import numpy as np
import pytest

import dualrotor_jax as dj

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _run(cmd, **kw):
    done = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=600, **kw)
    assert done.returncode == 0, f"{cmd}\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    return done.stdout


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    for folder in ("dualrotor_jax", "studies"):
        shutil.copytree(ROOT / folder, src / folder, ignore=shutil.ignore_patterns("__pycache__"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, src / name)
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", src, "-w", tmp / "dist"])
    (wheel,) = (tmp / "dist").glob("dualrotor_jax-*.whl")
    venv = tmp / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", venv])
    python = venv / "bin" / "python"
    _run([sys.executable, "-m", "pip", "--python", python, "install", "--no-deps", "-q", wheel])
    # the fresh environment's dependencies: this environment's site-packages
    site = pathlib.Path(_run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"]).strip())
    (site / "project-dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    work = tmp / "work"
    work.mkdir()
    return venv, work


def test_the_wheel_carries_the_package_data(installed):
    venv, work = installed
    out = _run([venv / "bin" / "python", "-c",
                "import dualrotor_jax as dj, pathlib; p = pathlib.Path(dj.__file__).parent; "
                "print(p); print((p / 'py.typed').is_file() and (p / 'parameters.json').is_file()); "
                "print(len(list((p / 'studies').glob('*.toml'))))"],
               cwd=work)
    where, typed, n_studies = out.split()
    assert pathlib.Path(where).is_relative_to(venv)  # the installed copy, not the sources
    assert typed == "True" and int(n_studies) == len(list((ROOT / "studies").glob("*.toml")))


def test_dualrotor_run_on_a_shipped_study(installed):
    venv, work = installed
    out = work / "default.h5"
    stdout = _run([venv / "bin" / "dualrotor", "run", "default", "--speeds", "400:500:50", "-o", out, "--no-progress"],
                  cwd=work)
    assert f"wrote {out}" in stdout and "status: all points ok" in stdout
    ds = dj.load(out)
    np.testing.assert_array_equal(ds.speed.values, [400.0, 450.0, 500.0])
    assert ds.attrs["Conventions"] == "CF-1.10" and ds.attrs["dualrotor_jax_version"] == dj.__version__
    assert np.all(ds.dynamic_load.values > 0) and np.all(np.isfinite(ds.T_r.values))
