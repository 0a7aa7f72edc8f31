"""Warm starts: the command line keeps the compiled programs in a per-user cache
(``$XDG_CACHE_HOME/dualrotor-jax/jax``), so that a second run of the same study shape
loads them instead of compiling; ``--no-cache`` and ``DUALROTOR_NO_CACHE=1`` opt out;
the library leaves JAX's settings alone unless asked."""

import contextlib
import os
import pathlib
import subprocess
import sys

import jax

from dualrotor_jax._cli.main import _cache_for, build_parser
from dualrotor_jax._engine import progress as engine_progress
from dualrotor_jax._engine.cache import compilation_cache, default_cache_dir

ROOT = pathlib.Path(__file__).resolve().parents[1]

TINY = '[grid]\ne1 = ["3 um"]\n[speeds]\nvalues = [400, 430]\n[solver]\nsettle_time = "0 s"\nrecord_revolutions = 1\n'

#: The command line, with JAX's compiler log (cache hits and misses) on stderr.
_WITH_COMPILER_LOG = (
    "import logging, sys; logging.basicConfig(); logging.getLogger('jax._src.compiler').setLevel(logging.DEBUG); "
    "from dualrotor_jax._cli.main import main; sys.exit(main(sys.argv[1:]))"
)

#: The sweep's programs: the start state and the continuation (_engine/batched.py),
#: compiled from their saved traces (_engine/traces.py).
PROGRAMS = ("jit_start_program", "jit_sweep_program")


def _cli(tmp_path, home, *extra, no_cache_env=False):
    env = {k: v for k, v in os.environ.items() if k != "DUALROTOR_NO_CACHE"}
    env.update(XDG_CACHE_HOME=str(home), PYTHONPATH=str(ROOT))
    if no_cache_env:
        env["DUALROTOR_NO_CACHE"] = "1"
    study = tmp_path / "tiny.toml"
    study.write_text(TINY)
    argv = ["run", str(study), "-o", str(tmp_path / "out.h5"), "--force", "-q", *extra]
    cmd = [sys.executable, "-c", _WITH_COMPILER_LOG, *argv]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=env, cwd=tmp_path)
    assert run.returncode == 0, run.stderr[-3000:]
    return run.stderr


def test_second_run_loads_the_sweep_from_the_cache(tmp_path):
    home = tmp_path / "cache"
    cold = _cli(tmp_path, home)
    folder = home / "dualrotor-jax" / "jax"
    written = sorted(p.name for p in folder.iterdir())
    for program in PROGRAMS:
        assert any(name.startswith(program + "-") for name in written), (program, written)
        assert f"Persistent compilation cache hit for '{program}'" not in cold
    assert "because it uses host callbacks" not in cold
    traces = sorted(p.name for p in (folder / "traces").iterdir())
    assert [name.split("-")[0] for name in traces] == ["start", "sweep"], traces
    warm = _cli(tmp_path, home)
    for program in PROGRAMS:
        assert f"Persistent compilation cache hit for '{program}'" in warm, warm[-3000:]
    assert sorted(p.name for p in folder.iterdir()) == written  # nothing compiled anew
    assert sorted(p.name for p in (folder / "traces").iterdir()) == traces  # nor traced


def test_opting_out(monkeypatch):
    """``--no-cache`` or ``DUALROTOR_NO_CACHE=1`` (anything but empty or 0): no cache."""
    parse = build_parser().parse_args
    monkeypatch.delenv("DUALROTOR_NO_CACHE", raising=False)
    assert isinstance(_cache_for(parse(["run", "--no-cache"])), contextlib.nullcontext)
    assert not isinstance(_cache_for(parse(["run"])), contextlib.nullcontext)
    for value, off in (("1", True), ("yes", True), ("0", False), ("", False)):
        monkeypatch.setenv("DUALROTOR_NO_CACHE", value)
        assert isinstance(_cache_for(parse(["point", "--speed", "500"])), contextlib.nullcontext) is off, value


def test_the_library_leaves_jax_settings_alone(tmp_path, monkeypatch):
    """Importing and running the package sets no cache; the command line's cache is
    undone when the command ends; with the cache on, progress bars run the cacheable
    program (no per-speed callback) and advance per chunk."""
    assert jax.config.jax_compilation_cache_dir is None
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert default_cache_dir() == tmp_path / "dualrotor-jax" / "jax"
    with engine_progress.reporting(engine_progress.Reporter()):
        assert engine_progress.reports_wanted()
        with compilation_cache() as folder:
            assert folder == default_cache_dir() and folder.is_dir()
            assert jax.config.jax_compilation_cache_dir == str(folder)
            assert not engine_progress.reports_wanted()
    assert jax.config.jax_compilation_cache_dir is None
