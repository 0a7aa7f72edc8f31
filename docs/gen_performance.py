"""Render the performance page from the benchmark scripts' results.

    python docs/gen_performance.py            # prints the page's Markdown

Every number on the page is read from ``benchmarks/results/*.json``, which the
benchmark scripts write (``benchmarks/README.md`` says what each measures); nothing
is typed by hand. Each file is shown with the machine it records. The docs build
calls :func:`render` from ``docs/hooks.py``.
"""

from __future__ import annotations

import json
import math
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"

# what each result file measures, by the script that writes it (the file stem's prefix)
WHAT = {
    "ci": "`benchmarks/ci.py` (run by `.ci/run` after the tests): the engine's member-steps/s at "
          "batches 1, 64 and 512 against a numba scalar RK4 and the same RK4 as a bare "
          "`lax.scan` (the floor), measured in the same run, one pinned core; both cores "
          "against one thread; the main job's compile, cold and warm.",
    "bench_sweep": "`benchmarks/bench_sweep.py`: the engine against numba, the bare `lax.scan` "
                   "floor and `scipy.integrate.solve_ivp`, per batch size.",
    "orders": "`benchmarks/bench_orders.py`: the cost of order tracking.",
    "workers": "`benchmarks/bench_workers.py`: a study on one and on two Dask workers.",
    "convergence": "`benchmarks/convergence.py`: the convergence study of the default windows "
                   "(read on the [convergence page](convergence.md)).",
    "ensembles": "`benchmarks/bench_ensembles.py`: the member-step rates of `basin_stability` and "
                 "of a replicated `refine_jumps` against the engine's own sweep of a large batch, "
                 "measured in the same run, with the wall times their targets speak of.",
    "gpu": "`benchmarks/gpu.py`: the batch scaling of the engine on a GPU.",
}


def _fmt(v) -> str:
    """A number to three significant digits (integers as they are), anything else as text."""
    if isinstance(v, bool) or v is None:
        return str(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            return str(v)
        if v != 0 and (abs(v) >= 1e5 or abs(v) < 1e-3):
            return f"{v:.3g}"
        return f"{v:.3g}" if abs(v) < 100 else f"{v:.0f}"
    return str(v)


def _scalars(d: dict) -> dict:
    return {k: v for k, v in d.items() if isinstance(v, (int, float, str, bool)) or v is None}


def _table(rows: list[dict]) -> list[str]:
    """A Markdown table of the scalar fields of ``rows`` (columns in first-seen order)."""
    cols: list[str] = []
    for r in rows:
        cols += [k for k in _scalars(r) if k not in cols]
    if not cols:
        return []
    out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    out += ["| " + " | ".join(_fmt(r.get(c, "")) for c in cols) + " |" for r in rows]
    return out + [""]


def _pairs(d: dict, key: str, value: str) -> list[str]:
    rows = [{key: k, value: v} for k, v in d.items() if isinstance(v, (int, float))]
    return _table(rows)


def machine_line(data) -> str:
    """The machine a result records, in words (or that it records none)."""
    m = data.get("machine") if isinstance(data, dict) else None
    if isinstance(m, str):
        m = {"cpu_model": m}
    if not isinstance(m, dict):
        return "Machine: not recorded in the file."
    cpu = m.get("cpu_model") or m.get("cpu") or "unknown CPU"
    parts = [f"Machine: {cpu}"]
    if m.get("nproc") or data.get("cpus"):
        parts.append(f"{m.get('nproc') or data.get('cpus')} CPUs")
    if m.get("cpu_simd"):
        parts.append(f"SIMD {m['cpu_simd']}")
    if m.get("jax_version"):
        parts.append(f"JAX {m['jax_version']}")
    if m.get("package_commit"):
        dirty = " with uncommitted changes" if m.get("package_uncommitted_changes") else ""
        parts.append(f"package commit `{m['package_commit']}`{dirty}")
    if m.get("loadavg_1min") is not None:
        parts.append(f"load average {_fmt(float(m['loadavg_1min']))} at the start")
    return ", ".join(parts) + "."


def _ci(data: dict) -> list[str]:
    rates, ratios = data.get("best_rates", {}), data.get("ratios", {})
    rows = []
    for b in data.get("batches", []):
        rows.append({
            "batch": b,
            "engine member-steps/s": rates.get(f"engine_{b}"),
            "engine / numba": ratios.get(f"engine_over_numba_{b}"),
            "engine / floor": ratios.get(f"engine_over_plain_jax_{b}"),
            "compile, warm (s)": data.get("compile_warm_s", {}).get(f"engine_{b}"),
        })
    out = _table(rows)
    extra = {"numba scalar member-steps/s": rates.get("numba"),
             "both cores / one thread": ratios.get("two_cores_over_one_thread"),
             "both cores / one core": ratios.get("two_cores_over_one_core"),
             "main job's compile, cold (s)": data.get("compile_cold_s", {}).get("engine_1"),
             "wall time of the benchmark (s)": data.get("total_s")}
    return out + _pairs({k: v for k, v in extra.items() if v is not None}, "quantity", "value")


def _ensembles(data: dict) -> list[str]:
    """One row per run of ``bench_ensembles.py``: its size, steps, times and rate, and
    its rate over the sweep's."""
    rows = []
    for name, size in (("sweep", "members"), ("basin", "samples"), ("refine", "replicas")):
        r = data.get(name)
        if isinstance(r, dict):
            rows.append({"run": name, "size": f"{r.get(size)} {size}", "speeds or jumps": r.get("speeds", r.get("jumps")),
                         "member-steps": r.get("member_steps"), "cold (s)": r.get("cold_s"), "warm (s)": r.get("warm_s"),
                         "member-steps/s": r.get("member_steps_per_s"),
                         "rate / sweep's": r.get("ratio_to_sweep", 1.0 if name == "sweep" else None),
                         "target (s)": r.get("target_s")})
    return _table([{k: ("-" if v is None else v) for k, v in r.items()} for r in rows])


def _generic(data) -> list[str]:
    """The file's main table: its ``ratios`` (or ``rows``, or ``engine``) records, else
    its top-level numbers."""
    if isinstance(data, list):
        return _table([r for r in data if isinstance(r, dict)])
    for key in ("ratios", "rows", "engine"):
        if isinstance(data.get(key), list):
            return _table([r for r in data[key] if isinstance(r, dict)])
        if isinstance(data.get(key), dict):
            return _pairs(data[key], "quantity", "value")
    out: list[str] = []
    for key, value in data.items():
        if isinstance(value, dict) and key != "machine" and all(isinstance(v, (int, float)) for v in value.values()):
            out += [f"`{key}`:", ""] + _pairs(value, "quantity", "value")
    scalars = {k: v for k, v in _scalars(data).items() if isinstance(v, (int, float)) and not isinstance(v, bool)}
    return (_pairs(scalars, "quantity", "value") if scalars else []) + out


def _writer(stem: str) -> str | None:
    """The script that writes ``stem.json``: the longest script name it starts with."""
    scripts = [*ROOT.glob("benchmarks/*.py"), *ROOT.glob("benchmarks/experiments/*.py")]
    names = sorted((p for p in scripts if stem.startswith(p.stem)), key=lambda p: -len(p.stem))
    return f"Written by `{names[0].relative_to(ROOT)}`." if names else None


def render(results: pathlib.Path = RESULTS) -> str:
    """The performance page: one section per ``results/*.json``, ``ci.json`` first."""
    files = sorted(results.glob("*.json"), key=lambda p: (p.stem != "ci", p.stem))
    lines = [
        "# Performance",
        "",
        "This page is generated from `benchmarks/results/*.json` when the docs are built "
        "(`docs/gen_performance.py`); each benchmark script writes its file and records the "
        "machine it ran on. Compare ratios measured in the same run; absolute rates depend "
        "on the machine and its load. How to run each benchmark: `benchmarks/README.md`.",
        "",
    ]
    if not any(p.stem.startswith("gpu") for p in files):
        lines += ["No GPU measurement is recorded: every file below was measured on a CPU. "
                  "`benchmarks/gpu.py` writes `results/gpu.json`, naming the device, when it runs on a GPU.", ""]
    for path in files:
        data = json.loads(path.read_text())
        what = next((t for k, t in WHAT.items() if path.stem.startswith(k)), None) or _writer(path.stem)
        lines += [f"## `{path.name}`", ""]
        if what:
            lines += [what, ""]
        lines += [machine_line(data), ""]
        render_file = {"ci": _ci, "ensembles": _ensembles}.get(path.stem, _generic)
        lines += render_file(data)
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.stdout.write(render())
