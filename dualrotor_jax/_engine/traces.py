"""Saved traces: the sweep's programs exported once per study shape, so that a later
process skips tracing them.

With the compilation cache on (:func:`~dualrotor_jax._engine.cache.enable_compilation_cache`,
the command line's default), a warm run still traced and lowered the sweep before
JAX found its compiled program on disk: about 4 s of Python for the main job's shape,
against 0.4 s to load the program. So each program compiled through :func:`compile_program`
is also exported (``jax.export``: its StableHLO, for this backend) into the ``traces``
folder of the cache; a later process with the same key deserialises it and compiles
the exported call, which the compilation cache then serves (main job's shape: 0.7 s
warm against 4.4 s, measured with ``benchmarks/ci.py``).

The program compiled is always the exported one while the cache is on, the first
time too, so a result never depends on whether the trace was found (and it is
bitwise the one the direct path compiles: ``tests/test_traces.py``). The key is a hash
of the program's name and static arguments, the shapes and dtypes of its inputs,
the compiler options, the backend, the versions of JAX, jaxlib, diffrax and
equinox, and the package's own source files: any change to the code traces afresh.
A trace that cannot be read is traced again and replaced. Like the compilation cache
it is trusted code: keep it where only you can write.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.metadata
import os
import pathlib
import tempfile

import jax
import numpy as np

from . import cache

__all__ = ["compile_program", "trace_dir", "spec", "TRACES_FOLDER"]

#: The folder inside the compilation cache that holds the exported programs.
TRACES_FOLDER = "traces"

#: Number of programs exported (traced) and loaded from a saved trace in this
#: process (the tests check that a second compile of a shape loads).
EXPORTED = 0
LOADED = 0

_PACKAGE = pathlib.Path(__file__).resolve().parents[1]


def trace_dir() -> pathlib.Path | None:
    """Where traces are kept now: the ``traces`` folder of the package's compilation
    cache while it is the one JAX uses, else None (no traces saved or read)."""
    active = cache.active_cache_dir()
    if active is None or jax.config.jax_compilation_cache_dir != str(active):
        return None
    return active / TRACES_FOLDER


@functools.lru_cache(maxsize=1)
def _code_fingerprint() -> str:
    """A hash of the package's Python sources and of the versions of what traces it."""
    h = hashlib.sha256()
    for name in ("jax", "jaxlib", "diffrax", "equinox", "numpy"):
        try:
            h.update(f"{name}={importlib.metadata.version(name)};".encode())
        except importlib.metadata.PackageNotFoundError:  # pragma: no cover
            h.update(f"{name}=?;".encode())
    for path in sorted(_PACKAGE.rglob("*.py")):
        h.update(str(path.relative_to(_PACKAGE)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def spec(tree):
    """``tree`` with every array replaced by its ``jax.ShapeDtypeStruct`` (what
    :func:`compile_program` lowers for)."""
    def one(x):
        return jax.ShapeDtypeStruct(np.shape(x), x.dtype if hasattr(x, "dtype") else np.asarray(x).dtype)

    return jax.tree.map(one, tree)


def _spec(args) -> str:
    leaves, treedef = jax.tree.flatten(spec(args))
    return repr((str(treedef), [(x.shape, np.dtype(x.dtype).str) for x in leaves]))


def _key(name: str, static, args, options) -> str:
    h = hashlib.sha256()
    parts = (name, repr(static), _spec(args), repr(sorted((options or {}).items())), jax.default_backend(),
             bool(jax.config.jax_enable_x64), _code_fingerprint())
    for part in parts:
        h.update(repr(part).encode())
        h.update(b"\0")
    return h.hexdigest()[:40]


def _write_atomic(path: pathlib.Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".part")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _load(path: pathlib.Path):
    try:
        return jax.export.deserialize(bytearray(path.read_bytes()))
    except Exception:  # missing, truncated or from an incompatible writer: trace again
        return None


def _named(fn, name: str):
    """``fn`` under the name ``<name>_program`` (what JAX names the compiled program,
    in its cache and its logs)."""

    def program(*args):
        return fn(*args)

    program.__name__ = program.__qualname__ = f"{name}_program"
    return program


def compile_program(name: str, fn, args: tuple, *, static=(), options=None, save: bool = True):
    """``fn(*args)`` compiled with ``options`` (XLA compiler options): through a saved
    trace where :func:`trace_dir` is set and ``save``, else directly.

    ``fn`` takes its static configuration by closure and ``static`` names it (part
    of the key, with ``name``); ``args`` are the inputs (arrays or
    ``jax.ShapeDtypeStruct``; pytrees of tuples and lists only, as an exported
    program's signature must be). Programs with host callbacks cannot be exported:
    pass ``save=False`` for those.
    """
    global EXPORTED, LOADED
    folder = trace_dir() if save else None
    if folder is None:
        return jax.jit(_named(fn, name), compiler_options=options).lower(*args).compile()
    path = folder / f"{name}-{_key(name, static, args, options)}.jaxexport"
    exported = _load(path) if path.exists() else None
    if exported is None:
        exported = jax.export.export(jax.jit(_named(fn, name)))(*args)
        EXPORTED += 1
        try:
            _write_atomic(path, bytes(exported.serialize()))
        except OSError:  # a read-only cache: run on without saving the trace
            pass
    else:
        LOADED += 1
    return jax.jit(_named(exported.call, name), compiler_options=options).lower(*args).compile()
