"""The package's compiled programs: one registry, one caching scheme.

Every driver (the sweep's start state and speed-scan segments, the continued
branches of the refinement, the operating point's path and recorded window) compiles
through :meth:`ProgramRegistry.compile`:

- with the same XLA:CPU options (:func:`compiler_options`);
- through JAX's persistent compilation cache and a saved trace (:mod:`.traces`) in
  the folder :func:`~dualrotor_jax._engine.cache.package_cache` chooses: the user's
  own JAX cache where one is configured, else the package's per-user folder, else
  none (``DUALROTOR_NO_CACHE=1``). JAX's settings are changed only around the
  compile and restored after it;
- once per process and shape: the registry keeps the compiled program by its name,
  static arguments, input shapes, options and backend.

A registry counts what it did in :attr:`ProgramRegistry.stats` (``compiled``,
``traced``, ``exported``, ``loaded``), so a caller can tell a warm run from a cold
one. The drivers use :data:`PROGRAMS` unless handed another registry.
"""

from __future__ import annotations

import contextlib
import threading

import jax

from . import cache, traces

__all__ = ["ProgramRegistry", "PROGRAMS", "compiler_options", "CPU_COMPILER_OPTIONS", "FAST_CPU_COMPILER_OPTIONS"]

#: XLA:CPU options of every compiled program. 512-bit vectors where the CPU has
#: AVX-512 (LLVM caps the width at what the CPU supports, so elsewhere it changes
#: nothing). No YNNPACK fusions: XLA hands the roller sums of shards above ~200
#: members to YNNPACK, whose reductions round differently from XLA's own loops, so a
#: member's result would depend on its shard's size.
CPU_COMPILER_OPTIONS = {"xla_cpu_prefer_vector_width": 512, "xla_cpu_experimental_ynn_fusion_type": ""}

#: The options of ``batch_invariant=False``: XLA's default YNNPACK fusions, faster on
#: large shards, with results that round differently by shard size.
FAST_CPU_COMPILER_OPTIONS = {"xla_cpu_prefer_vector_width": 512}


def compiler_options(batch_invariant: bool = True) -> dict | None:
    """The XLA compiler options for the default backend: :data:`CPU_COMPILER_OPTIONS`
    (or :data:`FAST_CPU_COMPILER_OPTIONS` where not ``batch_invariant``) on the CPU,
    none elsewhere."""
    if jax.default_backend() != "cpu":
        return None
    return dict(CPU_COMPILER_OPTIONS if batch_invariant else FAST_CPU_COMPILER_OPTIONS)


class ProgramRegistry:
    """Compiled programs by key, compiled at most once each (thread-safe).

    ``stats``: how many programs this registry compiled (``compiled``), and of
    those how many went through a saved trace that was written (``exported``, the
    program traced) or read (``loaded``, not traced), or were traced and compiled
    directly without a cache (``traced``).
    """

    def __init__(self):
        self._programs: dict = {}
        self._lock = threading.RLock()
        self.stats = {"compiled": 0, "traced": 0, "exported": 0, "loaded": 0}

    def __len__(self) -> int:
        return len(self._programs)

    def compile(self, name: str, fn, args: tuple, *, static=(), options=None, announce=None):
        """``fn(*args)`` compiled (a ``jax.stages.Compiled``), or the one compiled before
        for the same ``name``, ``static``, input shapes and ``options``.

        ``fn`` takes its static configuration by closure and ``static`` names it;
        ``args`` are arrays or ``jax.ShapeDtypeStruct`` in tuples and lists (an
        exported program's signature). The compile runs inside
        :func:`~dualrotor_jax._engine.cache.package_cache`. ``announce``: a context
        manager entered around the compile, where one is needed (progress, the log).
        """
        key = (name, repr(static), traces.signature(args), repr(sorted((options or {}).items())),
               jax.default_backend(), bool(jax.config.jax_enable_x64))
        with self._lock:
            program = self._programs.get(key)
            if program is None:
                with announce or contextlib.nullcontext(), cache.package_cache() as folder:
                    program, how = traces.compile_program(
                        name, fn, args, static=static, options=options,
                        folder=None if folder is None else folder / traces.TRACES_FOLDER)
                self.stats["compiled"] += 1
                self.stats[how] += 1
                self._programs[key] = program
            return program


#: The registry the drivers use by default (the process's compiled programs).
PROGRAMS = ProgramRegistry()
