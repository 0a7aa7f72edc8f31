"""The ``dualrotor`` command line: run studies, inspect and plot their results.

::

    dualrotor run STUDY.toml [-o OUT.h5] [--plot DIR] [--force] [--resume]
    dualrotor info OUT.h5
    dualrotor plot OUT.h5 [--var T_r --var F_b ...] [-o DIR]
    dualrotor plot OUT.h5 --map omega_up --x delta0 --y e1 --region B [-o DIR]
    dualrotor plot OUT.h5 --bode 1xLP [--polar 1xLP] [--order-map] [--rotor lp|hp|force] [--at e1=4e-6] [-o DIR]
    dualrotor campbell [STUDY.toml] [--param NAME=VALUE ...] [--bearing open|static|VALUE] --plot DIR
    dualrotor export OUT.h5 --csv OUT.csv
    dualrotor params [STUDY.toml] [--param NAME=VALUE ...] [--csv OUT.csv]
    dualrotor point --speed 675 --branch up [--plot DIR] [-o OUT.h5]
    dualrotor basin [STUDY.toml] [--speeds START:STOP:STEP] [--samples N] [--seed S] [-o OUT.h5] [--plot DIR]

``python -m dualrotor_jax`` with no arguments runs the default study (the default
run-up / run-down) into ``defaults.h5``. Every input problem is reported as one
``dualrotor: error: ...`` line with exit status 2, before anything is compiled
(``--debug`` adds the traceback); an internal error keeps its traceback and says how
to report it (exit status 70). See :mod:`~dualrotor_jax._cli.errors`.

Every command keeps compiled programs in the per-user compilation cache
(:mod:`~dualrotor_jax._engine.cache`), so that a second run of the same study shape
starts warm; ``--no-cache`` or ``DUALROTOR_NO_CACHE=1`` turns it off (for Dask
workers started by the command too).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import logging
import os
import pathlib
import re
import sys
import urllib.parse

from .._params.errors import InputError
from .._results.files import check_output_path, load, result_kind
from .._version import __version__
from .basin import add_parser as add_basin_parser
from .campbell import add_parser as add_campbell_parser
from .errors import report_error
from .interrupt import begin, interrupted, say_once
from .other_files import KINDS as _KINDS
from .other_files import other_summary, plot_other
from .maps import add_map_arguments, plot_maps
from .orders import add_order_arguments, plot_orders, wants_orders
from .export import add_parser as add_export_parser
from .params import add_parser as add_params_parser
from .point import add_parser as add_point_parser
from .point import parse_speeds

__all__ = ["main"]


class CLIError(InputError):
    pass


#: A run estimated to take longer than this (s) says so before it starts.
LONG_RUN_S = 60.0


def _say(line: str) -> None:
    print(f"dualrotor: {line}", file=sys.stderr)


def default_output(name: str) -> pathlib.Path:
    """``<name>.h5`` in the working directory, the study's name made a bare file name
    (``"../x"`` gives ``x.h5``): data never chooses where a file goes."""
    safe = re.sub(r"[^A-Za-z0-9._-]+", "_", name).lstrip("._-")[:100] or "study"
    return pathlib.Path.cwd() / f"{safe}.h5"


def _check_plot_folder(folder) -> None:
    """Before the run: ``--plot DIR`` is a folder, or can be made one."""
    p = pathlib.Path(folder).expanduser().resolve()
    existing = next(q for q in (p, *p.parents) if q.exists())
    if not existing.is_dir():
        raise CLIError(f"--plot {folder}: {existing} exists and is not a folder.")
    if not os.access(existing, os.W_OK):
        raise CLIError(f"--plot {folder}: the folder {existing} is not writable.")


def _resolution_arg(text: str):
    """``--refine-jumps``: a bare number is rad/s, a string carries its unit."""
    try:
        return float(text)
    except ValueError:
        return text


def _replicas(value) -> int:
    """``--replicas N``: a whole number >= 1 (default 1)."""
    if value is not None and value < 1:
        raise CLIError(f"--replicas {value}: expected a whole number >= 1.")
    return 1 if value is None else value


def _jump_lines(head: str, ds, resolution: float | None, replicas: int = 1, progress: bool = False) -> list[str]:
    """The jump table of a result's dynamic load, refined where ``resolution`` is given
    (over ``replicas`` perturbed continuations: medians and 5-95 % intervals; with
    the refinement's progress on stderr where ``progress``)."""
    from .._analysis.ensemble import replicated_jump_lines
    from .._analysis.jump_report import format_jump_frame, jump_frame
    from .._analysis.jumps import find_jumps
    from .._analysis.refine import refine_jumps

    if resolution is None:
        lines = [f"{head}jumps of the dynamic load (columns: dualrotor info --help):"]
        jumps = find_jumps(ds, "dynamic_load")
    elif replicas > 1:
        lines = [f"{head}jumps of the dynamic load, refined to {resolution:g} rad/s over {replicas} replicas "
                 "(median [5 %, 95 %]):"]
        return lines + ["  " + line for line in replicated_jump_lines(
            refine_jumps(ds, resolution, replicas=replicas, progress=progress))]
    else:
        lines = [f"{head}jumps of the dynamic load, refined to {resolution:g} rad/s (+- the uncertainty columns):"]
        jumps = refine_jumps(ds, resolution, progress=progress)
    table = format_jump_frame(jump_frame(jumps, skip_empty=True))
    return lines + ["  " + line for line in table.splitlines()]


def _summary_lines(result, resolution: float | None = None, replicas: int = 1, progress: bool = False) -> list[str]:
    """A compact description of a result: dims, grid, failures, jumps (refined to
    ``resolution`` rad/s where given, with its progress on stderr where ``progress``)."""
    from .._results.display import display_unit
    import numpy as np
    import xarray as xr

    from .._engine.status import Status

    lines = []
    items = (
        [(n.name, n.to_dataset()) for n in result.children.values()]
        if isinstance(result, xr.DataTree)
        else [("", result)]
    )
    study = json.loads(result.attrs.get("study", "{}") or "{}")
    if study:
        lines.append(f"study {study.get('name', '')!r} ({study.get('mode', '')}), "
                     f"{result.attrs.get('integrated_members', '?')} dynamic member(s) integrated, "
                     f"dualrotor-jax {result.attrs.get('dualrotor_jax_version', '?')}")
    if isinstance(result, xr.DataTree):
        lines.append(
            "an xarray.DataTree, one group per varied parameter: open it with dualrotor_jax.load(path) "
            'or xr.open_datatree(path, engine="h5netcdf") (xr.open_dataset sees only the empty root)'
        )
    for name, ds in items:
        head = f"[{name}] " if name else ""
        dims = ", ".join(f"{d}: {n}" for d, n in ds.sizes.items())
        lines.append(f"{head}dims: {dims}")
        s = ds.speed.values
        lines.append(f"{head}speeds: {s[0]:g} .. {s[-1]:g} rad/s ({s.size} speeds)")
        if "order" in ds.coords:
            lines.append(f"{head}orders tracked: {', '.join(str(o) for o in ds.order.values)}")
        for d in ds.dims:
            if d not in ("direction", "speed", "member", "point", "order", "state") and d in ds.coords:
                shown, scale = display_unit(ds[d].attrs.get("units"))  # as the jump table shows it
                label = f"{d} [{shown}]" if shown else d
                lines.append(f"{head}grid {label}: {', '.join(f'{v * scale:g}' for v in ds[d].values)}")
        if "status" in ds:
            bad = int(np.count_nonzero(ds.status.values))
            if bad:
                codes = np.unique(ds.status.values[ds.status.values != 0])
                names = sorted({f.name for c in codes for f in Status if f.value and c & f.value})
                lines.append(f"{head}FAILURES: {bad} of {ds.status.size} (member, direction, speed) "
                             f"points flagged: {', '.join(names)}")
            else:
                lines.append(f"{head}status: all points ok")
        if "dynamic_load" in ds:
            lines.extend(_jump_lines(head, ds, resolution, replicas, progress))
    return lines


def _check_scheduler(address: str) -> str:
    """``--scheduler``: a Dask scheduler address ``SCHEME://HOST:PORT`` (``tcp://host:8786``)."""
    try:
        url = urllib.parse.urlsplit(address)
        ok = bool(url.scheme and url.hostname and url.port)
    except ValueError:
        ok = False
    if not ok:
        raise CLIError(f"--scheduler {address!r}: expected a Dask scheduler address SCHEME://HOST:PORT, "
                       "e.g. tcp://localhost:8786.")
    return address


def _executor(args):
    """The Dask executor of ``--workers`` / ``--scheduler`` (None: this process)."""
    from .._study.executor import resolve_executor

    if args.workers is None and args.scheduler is None:
        return None
    if args.scheduler is not None:
        _check_scheduler(args.scheduler)
    try:
        return resolve_executor(workers=args.workers, scheduler=args.scheduler)
    except (OSError, TimeoutError) as exc:
        where = f"--scheduler {args.scheduler}" if args.scheduler else f"--workers {args.workers}"
        raise CLIError(f"{where}: cannot reach the Dask cluster ({' '.join(str(exc).split()) or type(exc).__name__}); "
                       "is the scheduler running at that address?") from None


def _cmd_run(args) -> int:
    # The modules are imported where they are first needed, the engine and the plots
    # after the study is checked: a refused study file answers before they load.
    from .._study.output import check_not_an_input
    from .._study.size import runtime_estimate
    from .._study.study_file import default_study, read_study

    study = read_study(args.study) if args.study else default_study()
    if args.speeds is not None:  # a quick look at a study on a few speeds
        study = study.replace(speeds=parse_speeds(args.speeds))
    out = check_output_path(args.output if args.output is not None else default_output(study.name), side_files=True)
    check_not_an_input(out, [args.study])
    progress = not (args.no_progress or args.quiet)  # a bar on a terminal, else lines
    if args.threads is not None and args.threads < 1:
        raise CLIError(f"--threads {args.threads}: expected a whole number >= 1.")
    if args.plot:
        _check_plot_folder(args.plot)
    if args.refine_jumps is not None:
        study = study.replace(jump_resolution=args.refine_jumps)
    from .._engine.batched import default_threads
    from .._params.limits import check_refinement

    if study.jump_resolution is not None:  # before the study integrates
        check_refinement(study.jump_resolution, study.speeds)
    if args.replicas is not None:
        study = study.replace(jump_replicas=args.replicas)
    # also checks steps per window and phases: refusals come here
    estimate = runtime_estimate(study, threads=args.workers or args.threads or default_threads())
    if estimate.seconds >= LONG_RUN_S:
        _say(estimate.text())
    from .._plot.sweep import figure_stem, plot_result

    executor = _executor(args)
    try:
        result = study.run(
            progress=progress, output=out, resume=args.resume, overwrite=args.force, executor=executor,
            threads=args.threads, report=_say,
        )
    except KeyboardInterrupt:
        say_once(_interrupted_line(out, args))
        return 130
    finally:
        if executor is not None:
            executor.close()
    print(f"wrote {out}")
    for line in [] if args.quiet else _summary_lines(result, study.jump_resolution, study.jump_replicas,
                                                              progress):
        print(line)
    if args.plot:
        for p in plot_result(result, list(study.plot_vars), args.plot, stem=figure_stem(result, study.name)):
            print(f"plot {p}")
    if args.strict and _has_failures(result):
        return 1
    return 0


def _interrupted_line(out: pathlib.Path, args) -> str:
    """What an interrupted ``run`` says: where its finished chunks are and the rerun
    that completes them (``--resume``, with ``--force`` where the output holds another file)."""
    partial = out.with_name(out.name + ".partial")
    if not partial.exists():
        return "interrupted before any chunk was finished; nothing was written."
    rerun = "--resume --force" if args.force and out.exists() else "--resume"
    study = f" {args.study}" if args.study else ""
    return (f"interrupted; the finished chunks are kept in {partial.name}: "
            f"`dualrotor run{study} -o {out} {rerun}` completes it.")


def _has_failures(result) -> bool:
    import numpy as np
    import xarray as xr

    if isinstance(result, xr.DataTree):
        return any(_has_failures(n.to_dataset()) for n in result.children.values())
    return "status" in result and bool(np.any(result.status.values != 0))


def _refinable(result, resolution) -> None:
    """``info --refine-jumps``: a sweep or study file, refined finer than its grid."""
    from .._params.limits import check_refinement

    kind = result_kind(result)
    if kind not in ("sweep", "study"):
        raise CLIError(f"--refine-jumps: {_KINDS[kind]} has no jumps to refine (only sweeps and studies do).")
    nodes = [n.to_dataset() for n in result.children.values()] if kind == "study" else [result]
    for ds in nodes:
        check_refinement(resolution, ds.speed.values)


def _cmd_info(args) -> int:
    from .._study.definition import check_jump_resolution

    result = load(args.file, verify=not args.no_verify)
    resolution = None if args.refine_jumps is None else check_jump_resolution(args.refine_jumps)
    if resolution is not None:
        _refinable(result, resolution)
    if args.no_verify:
        print("not verified (--no-verify): the data may be damaged or edited")
    kind = result_kind(result)
    replicas = _replicas(args.replicas)
    lines = _summary_lines(result, resolution, replicas, not args.quiet) if kind in ("sweep", "study") else other_summary(result, kind)
    for line in lines:
        print(line)
    return 0


def _cmd_plot(args) -> int:
    from .._plot.sweep import figure_stem, plot_result

    result = load(args.file)
    kind = result_kind(result)
    if kind not in ("sweep", "study"):
        for p in plot_other(result, kind, args):
            print(f"plot {p}")
        return 0
    outdir = pathlib.Path(args.output or ".")
    stem = figure_stem(result, pathlib.Path(args.file).stem)
    sweeps = plot_result(result, args.var, outdir, stem=stem) if args.var or not (args.map or wants_orders(args)) else []
    for p in sweeps + plot_maps(result, args, outdir, stem) + plot_orders(result, args, outdir, stem):
        print(f"plot {p}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from .._analysis.jump_report import column_help

    parser = argparse.ArgumentParser(prog="dualrotor", description="Dual-rotor inter-shaft bearing dynamics and thermal studies.")

    parser.add_argument("--version", action="version", version=f"dualrotor-jax {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    tables = dict(epilog="The jump table's columns (speeds in rad/s):\n" + column_help(),
                  formatter_class=argparse.RawDescriptionHelpFormatter)
    run = sub.add_parser("run", help="run a study file (or the default study)", **tables)
    run.add_argument("study", nargs="?", help="study TOML file, or the name of a study shipped with the package (default, paper, fig09_dynamic_load, ...); default: the default run-up / run-down")
    run.add_argument("-o", "--output", help="output HDF5 file (default: <study name>.h5)")
    run.add_argument("--plot", metavar="DIR", help="also write PNG figures into DIR")
    run.add_argument("--speeds", metavar="START:STOP:STEP", help="run the study over these LP speeds (rad/s, STOP included) instead of its own")
    run.add_argument("--force", action="store_true",
                     help="replace an existing output file once the new result is complete; discard a checkpoint not resumed")
    run.add_argument("--resume", action="store_true",
                     help="resume or start: complete an interrupted run from its checkpoint OUT.h5.partial, or start if there is none")
    run.add_argument("--strict", action="store_true", help="exit 1 if any point failed")
    run.add_argument("--refine-jumps", metavar="RES", type=_resolution_arg, help="refine the jump speeds to RES rad/s (e.g. 1, or '1 rad/s'; "
                     "dualrotor_jax.refine_jumps); overrides the study's [jumps] resolution")
    run.add_argument("--replicas", metavar="N", type=int, help="refine each jump N times from perturbed states: medians "
                     "and 5-95 %% intervals; overrides the study's [jumps] replicas")
    run.add_argument("--no-progress", action="store_true",
                     help="no progress (a bar on a terminal, else a line at least every 30 s, on stderr)")
    run.add_argument("--threads", type=int, metavar="N", help="threads integrating in this process, one chunk each, or a chunk's members split over them (default: every core it may use)")
    where = run.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, metavar="N", help="run the chunks on a local Dask cluster of N worker processes")
    where.add_argument("--scheduler", metavar="ADDRESS", help="run the chunks on an existing Dask cluster (tcp://host:port)")
    run.set_defaults(func=_cmd_run)

    info = sub.add_parser("info", help="describe a result file: dims, grid, failures, jumps", **tables)
    info.add_argument("file")
    info.add_argument("--refine-jumps", metavar="RES", type=_resolution_arg, help="refine the jump speeds to RES rad/s from the file's stored end states")
    info.add_argument("--no-verify", action="store_true",
                      help="describe a file whose SHA-256 digest is missing or does not match (to inspect it)")
    info.add_argument("--replicas", metavar="N", type=int, help="with --refine-jumps: N perturbed continuations per jump")
    info.set_defaults(func=_cmd_info)

    plot = sub.add_parser("plot", help="plot variables of a result file")
    plot.add_argument("file")
    plot.add_argument("--var", action="append", default=[],
                      help="variable to plot, by name or paper symbol (F_b, Q_l, n_b, ...); repeatable; "
                           "default (without --map): the study's [plot] vars, else F_b, LP amplitude and T_r")
    add_map_arguments(plot)
    add_order_arguments(plot)
    plot.add_argument("-o", "--output", metavar="DIR", help="folder for the PNG files (default: .)")
    plot.set_defaults(func=_cmd_plot)

    add_point_parser(sub)
    add_basin_parser(sub)
    add_campbell_parser(sub)
    add_export_parser(sub)
    add_params_parser(sub)
    for command in (parser, *sub.choices.values()):
        _add_global_options(command)
    return parser


#: The global options and their values when not given (before or after the subcommand).
GLOBAL_DEFAULTS = {"quiet": False, "verbose": 0, "debug": False, "no_cache": False}


def _add_global_options(parser: argparse.ArgumentParser) -> None:
    """``-q``, ``-v``/``-vv``, ``--debug``, ``--no-cache``: accepted before and after the
    subcommand. Defaults are suppressed so that a value given on one side is not
    reset by the other; :func:`parse_args` fills them in."""
    quiet = argparse.SUPPRESS
    parser.add_argument("-q", "--quiet", action="store_true", default=quiet, help="no progress and no summary")
    parser.add_argument("-v", "--verbose", action="count", default=quiet,
                        help="log what runs and how long it takes (-vv: per chunk)")
    parser.add_argument("--debug", action="store_true", default=quiet, help="show the full traceback of a refusal")
    parser.add_argument("--no-cache", action="store_true", default=quiet,
                        help=f"do not use the persistent compilation cache ({_cache_dir_text()}; "
                             "also DUALROTOR_NO_CACHE=1)")


def _cache_dir_text() -> str:
    """Where the compilation cache is in this environment, with ``~`` for the home."""
    from .._engine.cache import default_cache_dir

    path = str(default_cache_dir())
    home = os.path.expanduser("~")
    return "~" + path[len(home):] if home not in ("", "/") and path.startswith(home + os.sep) else path


def parse_args(parser: argparse.ArgumentParser, argv: list[str] | None = None) -> argparse.Namespace:
    """``parser.parse_args`` with the global options' defaults filled in; ``-q`` with
    ``-v`` is refused wherever each was given."""
    args = parser.parse_args(argv)
    for name, value in GLOBAL_DEFAULTS.items():
        if not hasattr(args, name):
            setattr(args, name, value)
    if args.quiet and args.verbose:
        parser.error("argument -q/--quiet: not allowed with argument -v/--verbose")
    return args


@contextlib.contextmanager
def _logging_for(args):
    """With ``--verbose``, the package's log lines (INFO; DEBUG with -vv) on stderr."""
    level = {0: None, 1: logging.INFO}.get(getattr(args, "verbose", 0), logging.DEBUG)
    logger = logging.getLogger("dualrotor_jax")
    if level is None:
        yield
        return
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("dualrotor: %(message)s"))
    before = logger.level
    logger.addHandler(handler)
    logger.setLevel(level)
    try:
        yield
    finally:
        logger.removeHandler(handler)
        logger.setLevel(before)


def _cache_for(args):
    """Warm starts: the compiled programs kept in a per-user cache (``_engine/cache.py``)
    while the command runs, unless ``--no-cache`` or ``DUALROTOR_NO_CACHE=1``."""
    from .._engine.cache import cache_opted_out, compilation_cache, without_cache

    off = getattr(args, "no_cache", False) or cache_opted_out()
    return without_cache() if off else compilation_cache()


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parse_args(parser, argv)
    if not interrupted():
        begin()
    try:
        with _logging_for(args), _cache_for(args):
            return int(args.func(args) or 0)
    except KeyboardInterrupt:
        say_once("interrupted.")
        return 130
    except Exception as exc:  # a refusal in one line, a bug with its traceback (_cli.errors)
        return report_error(exc, debug=args.debug)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
