"""Saved traces: the package's programs exported once per shape, so that a later
process skips tracing them.

With a compilation cache in use (:func:`~dualrotor_jax._engine.cache.package_cache`)
a warm run would still trace and lower each program before JAX finds its compiled
form on disk: seconds of Python, against a fraction of a second to load it. So each
program compiled through :func:`compile_program` with a folder is also exported
(``jax.export``: its StableHLO, for this backend) into that folder; a later process
with the same key deserialises it and compiles the exported call, which the
compilation cache then serves.

The program compiled is always the exported one while a folder is given, the first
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

__all__ = ["compile_program", "spec", "signature", "TRACES_FOLDER"]

#: The folder inside the compilation cache that holds the exported programs.
TRACES_FOLDER = "traces"

_PACKAGE = pathlib.Path(__file__).resolve().parents[1]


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


def signature(args) -> str:
    """The tree structure, shapes and dtypes of ``args``, as text (part of a key)."""
    leaves, treedef = jax.tree.flatten(spec(args))
    return repr((str(treedef), [(x.shape, np.dtype(x.dtype).str) for x in leaves]))


def _key(name: str, static, args, options) -> str:
    h = hashlib.sha256()
    parts = (name, repr(static), signature(args), repr(sorted((options or {}).items())), jax.default_backend(),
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


def compile_program(name: str, fn, args: tuple, *, static=(), options=None, folder: pathlib.Path | None = None):
    """``fn(*args)`` compiled with ``options`` (XLA compiler options): through a saved
    trace in ``folder`` where one is given, else directly. Returns ``(compiled,
    how)``, ``how`` being ``"traced"`` (compiled directly), ``"exported"`` (traced
    and its trace written) or ``"loaded"`` (its trace read).

    ``fn`` takes its static configuration by closure and ``static`` names it (part
    of the key, with ``name``); ``args`` are the inputs (arrays or
    ``jax.ShapeDtypeStruct``; pytrees of tuples and lists only, as an exported
    program's signature must be). A program that holds a host callback cannot be
    exported: it is compiled directly, and JAX's persistent cache does not keep it.
    """
    if folder is None:
        return jax.jit(_named(fn, name), compiler_options=options).lower(*args).compile(), "traced"
    path = folder / f"{name}-{_key(name, static, args, options)}.jaxexport"
    exported = _load(path) if path.exists() else None
    how = "loaded"
    if exported is None:
        try:
            exported, how = jax.export.export(jax.jit(_named(fn, name)))(*args), "exported"
        except NotImplementedError:  # a host callback (an equinox runtime check): no trace
            return jax.jit(_named(fn, name), compiler_options=options).lower(*args).compile(), "traced"
        try:
            _write_atomic(path, bytes(exported.serialize()))
        except OSError:  # a read-only cache: run on without saving the trace
            pass
    return jax.jit(_named(exported.call, name), compiler_options=options).lower(*args).compile(), how
