"""Warm starts: the package's programs are compiled through a per-user cache
(``$XDG_CACHE_HOME/dualrotor-jax/jax``, or the user's own JAX cache), from Python and
the command line, so that a second process running the same shape loads them
instead of compiling; ``--no-cache`` and ``DUALROTOR_NO_CACHE=1`` opt out; the
user's JAX settings are the same after a call as before."""

import json
import os
import pathlib
import subprocess
import sys

import jax

from dualrotor_jax._cli.main import _cache_for, build_parser
from dualrotor_jax._engine.cache import compilation_cache, default_cache_dir, package_cache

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


#: A 4-speed sweep from Python, JAX's compiler log on stderr; prints the JAX cache
#: settings before and after the call. ``argv[1]``: a JAX cache of the user's own.
_PYTHON_SWEEP = """
import json, logging, sys
logging.basicConfig()
logging.getLogger("jax._src.compiler").setLevel(logging.DEBUG)
import jax
if len(sys.argv) > 1:
    jax.config.update("jax_compilation_cache_dir", sys.argv[1])
import dualrotor_jax as dj
keys = ("jax_compilation_cache_dir", "jax_persistent_cache_min_compile_time_secs",
        "jax_persistent_cache_min_entry_size_bytes", "jax_enable_x64")
before = {k: getattr(jax.config, k) for k in keys}
ds = dj.sweep(dj.default_params(), [600.0, 620.0, 640.0, 660.0], thermal=False,
              config=dj.SweepConfig(settle_time=0.002, record_revolutions=2))
print(json.dumps({"before": before, "after": {k: getattr(jax.config, k) for k in keys},
                  "dynamic_load": ds["dynamic_load"].values.tolist()}))
"""


def _python(home, *argv):
    env = {k: v for k, v in os.environ.items() if k != "DUALROTOR_NO_CACHE"}
    env.update(XDG_CACHE_HOME=str(home), PYTHONPATH=str(ROOT))
    run = subprocess.run([sys.executable, "-c", _PYTHON_SWEEP, *map(str, argv)], capture_output=True, text=True,
                         timeout=600, env=env)
    assert run.returncode == 0, run.stderr[-3000:]
    return json.loads(run.stdout.strip().splitlines()[-1]), run.stderr


def test_a_second_process_loads_the_sweep_from_the_cache(tmp_path):
    """From Python, without asking: the first process compiles the sweep's programs
    into the package's folder and saves their traces. A second process, the command
    line on a study of the same shape, loads the sweep's programs from that folder
    (it compiles the thermal network's, which the first did not run); a third,
    Python again with that folder as the user's own JAX cache (JAX's keys name the
    folder), loads them too. Neither writes anything new or touches another folder,
    and no Python process sees its JAX settings changed by the call."""
    home = tmp_path / "home"
    cold, cold_log = _python(home)
    folder = home / "dualrotor-jax" / "jax"
    for program in PROGRAMS:
        assert any(p.name.startswith(program + "-") for p in folder.iterdir()), program
        assert f"Persistent compilation cache hit for '{program}'" not in cold_log
    assert "because it uses host callbacks" not in cold_log
    traces = sorted(p.name for p in (folder / "traces").iterdir())
    assert [name.split("-")[0] for name in traces] == ["start", "sweep"], traces
    cli_log = _cli(tmp_path, home)
    for program in PROGRAMS:
        assert f"Persistent compilation cache hit for '{program}'" in cli_log, cli_log[-3000:]
    after = sorted(p.name for p in (folder / "traces").iterdir())
    assert [n for n in after if n.split("-")[0] in ("start", "sweep")] == traces  # the sweep's not traced anew
    written = sorted(p.name for p in folder.rglob("*"))  # with the thermal network's programs
    elsewhere = tmp_path / "elsewhere"
    warm, warm_log = _python(elsewhere, folder)
    for program in PROGRAMS:
        assert f"Persistent compilation cache hit for '{program}'" in warm_log, warm_log[-3000:]
    assert sorted(p.name for p in folder.rglob("*")) == written  # nothing compiled or traced anew
    assert not (elsewhere / "dualrotor-jax").exists()  # the user's cache, not the package's folder
    assert warm["dynamic_load"] == cold["dynamic_load"]
    for run in (cold, warm):
        assert run["after"] == run["before"]
    assert cold["before"]["jax_compilation_cache_dir"] is None and warm["before"]["jax_compilation_cache_dir"] == str(folder)


def test_opting_out(tmp_path, monkeypatch):
    """``--no-cache`` or ``DUALROTOR_NO_CACHE=1`` (anything but empty or 0): no cache."""
    parse = build_parser().parse_args
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))

    def cached(argv):
        with _cache_for(parse(argv)), package_cache() as folder:
            return folder is not None

    monkeypatch.delenv("DUALROTOR_NO_CACHE", raising=False)
    assert not cached(["run", "--no-cache"]) and cached(["run"])
    assert "DUALROTOR_NO_CACHE" not in os.environ  # the command's opt-out undone
    for value, off in (("1", True), ("yes", True), ("0", False), ("", False)):
        monkeypatch.setenv("DUALROTOR_NO_CACHE", value)
        assert cached(["point", "--speed", "500"]) is not off, value


def test_the_package_cache_is_scoped(tmp_path, monkeypatch):
    """The package's cache is JAX's only inside :func:`package_cache`; the user's own
    directory wins; ``DUALROTOR_NO_CACHE=1`` turns it off; the command line's cache
    is undone when the command ends."""
    assert jax.config.jax_compilation_cache_dir is None
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.delenv("DUALROTOR_NO_CACHE")
    assert default_cache_dir() == tmp_path / "dualrotor-jax" / "jax"
    min_time = jax.config.jax_persistent_cache_min_compile_time_secs
    with package_cache() as folder:
        assert folder == default_cache_dir() and folder.is_dir()
        assert jax.config.jax_compilation_cache_dir == str(folder)
    assert jax.config.jax_compilation_cache_dir is None
    assert jax.config.jax_persistent_cache_min_compile_time_secs == min_time
    with compilation_cache(tmp_path / "theirs") as theirs:
        with package_cache() as folder:
            assert folder == theirs
        assert jax.config.jax_compilation_cache_dir == str(theirs)
    assert jax.config.jax_compilation_cache_dir is None
    monkeypatch.setenv("DUALROTOR_NO_CACHE", "1")
    with package_cache() as folder:
        assert folder is None and jax.config.jax_compilation_cache_dir is None
