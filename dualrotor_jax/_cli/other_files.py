"""``info`` and ``plot`` of the files that are not sweeps or studies: a jump table, an
operating point (``dualrotor point -o``) and a Campbell diagram (``dualrotor campbell -o``).

``info`` prints what ``point`` and ``campbell`` print when they run; ``plot`` draws
their figures. The options of sweeps and studies (``--var``, ``--map``, ``--bode``,
...) are refused with one line saying what the file can plot.
"""

from __future__ import annotations


import pathlib


from .campbell import critical_table
from .orders import wants_orders
from .point import point_summary


__all__ = ["KINDS", "other_summary", "plot_other"]

#: What each kind of file is, for messages.
KINDS = {
    "sweep": "a sweep or study file",
    "study": "a one-at-a-time study file",
    "jumps": "a jump table (dualrotor_jax.find_jumps / refine_jumps, saved)",
    "point": "an operating-point file (dualrotor point -o)",
    "campbell": "a Campbell-diagram file (dualrotor campbell -o)",
    None: "this file",
}

_FIGURES = {
    "jumps": "nothing (plot the study's file: dualrotor plot STUDY.h5 --map omega_up --x ... --y ...)",
    "point": "the time histories, orbits, Poincare sections, spectra and forces of each branch",
    "campbell": "the Campbell diagram (natural frequencies against LP speed, with the excitation lines)",
}


def other_summary(result, kind: str) -> list[str]:
    """The lines ``info`` prints for an operating point or a Campbell diagram."""
    import xarray as xr
    from .._analysis.campbell import critical_speeds
    from .._analysis.jump_report import format_jump_frame, jump_frame

    if kind == "point":
        return [f"{KINDS[kind]}; `dualrotor plot FILE` draws {_FIGURES[kind]}", *point_summary(result).splitlines()]
    if kind == "jumps":
        tables = [(n.name, n.to_dataset()) for n in result.children.values()] if isinstance(result, xr.DataTree) else [("", result)]
        lines = [KINDS[kind]]
        for name, ds in tables:
            lines += [f"[{name}]"] * bool(name) + format_jump_frame(jump_frame(ds, skip_empty=True)).splitlines()
        return lines
    s = result.speed.values
    head = (f"{KINDS[kind]}, {s.size} speeds {s[0]:g}..{s[-1]:g} rad/s: {result.attrs.get('bearing_note', '')}; "
            f"`dualrotor plot FILE` draws {_FIGURES[kind]}")
    return [head, *critical_table(critical_speeds(result)).splitlines()]


def plot_other(result, kind: str, args) -> list:
    """The figures of an operating point or a Campbell diagram into ``-o DIR``;
    the options of sweeps and studies are refused, saying what the file can plot."""
    from .._plot.campbell import plot_campbell
    from .._plot.operating_point import save_point_figures

    asked = [flag for flag, on in (("--var", args.var), ("--map", args.map), ("--bode/--polar/--order-map", wants_orders(args))) if on]
    if asked:
        raise ValueError(f"{args.file} is {KINDS[kind]}: {', '.join(asked)} apply to sweeps and studies; "
                         f"`dualrotor plot {args.file} [-o DIR]` draws {_FIGURES[kind]}.")
    if kind == "jumps":
        raise ValueError(f"{args.file} is {KINDS[kind]}: it draws {_FIGURES[kind]}.")
    outdir = pathlib.Path(args.output or ".")
    if kind == "point":
        return save_point_figures(result, outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    path = outdir / f"{pathlib.Path(args.file).stem}_campbell.png"
    plot_campbell(result, path)
    return [path]
