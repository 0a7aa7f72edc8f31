"""One operating point in depth: time histories, orbit, Poincare sections, spectrum
and bearing forces at one LP speed on a chosen branch (the paper's Figs. 5-8).

The branch is reached the way :func:`~dualrotor_jax.sweep` reaches it: the same
continuation (:func:`~dualrotor_jax._continuation.run_branch`), the same speed grid
and the same per-speed windows and steps (:func:`~dualrotor_jax._engine.schedule.make_schedule`).
At the requested speed the sweep's settle window is integrated as the sweep does it,
and then, in place of the sweep's record window, a longer recorded window from the
same state with the trajectory saved (the only place in the package that saves one:
the sweep integrates its statistics on the fly, MODEL.md section 3). The window's
first ``record_revolutions`` LP revolutions are thus the sweep's record window.

Choices, all options of :func:`analyze_point`:

- **Window.** ``revolutions`` LP revolutions (default 100), rounded up to a whole
  number of common periods when lambda is a small-integer ratio (lambda = 6/5: the
  common period is 5 LP revolutions = 6 HP revolutions). The step is the sweep's
  record step where one LP revolution holds a whole number of them, else that step
  shortened until it does: every LP revolution (a Poincare sample) ends on a step.
  HP-revolution samples are diffrax's interpolation where they fall between steps.
- **Spectrum.** Amplitude spectrum of each signal about its window mean, with the
  4-term Blackman-Harris window (side lobes below -92 dB, so a line's leakage never
  passes for a line of its own), normalised by ``sum(w)``: a line on a bin reads its
  amplitude. Line amplitudes are then measured by a least-squares fit of sinusoids at
  the identified combination frequencies (exact for any window length).
- **Lines.** Spectral peaks at least ``line_threshold`` (default 1 %) of a signal's
  largest peak and ``line_prominence`` (default 4) times the local floor are matched,
  within 1.5 bins, to ``p f_L + q f_H`` with ``|p| + |q| <= max_order`` (default 6),
  the lowest order winning where lambda is rational and combinations coincide;
  unmatched peaks are kept after the identified ones, labelled ``"?"``.
- **Classifier** (:func:`classify_response`): *periodic* if the state sampled once per
  LP revolution (displacements and velocities / omega_1 of both rotors) repeats after
  ``m <= 24`` revolutions to within ``period_tol`` (default 2 % of the RMS
  displacement: the roller passing leaves a ripple of ~0.5 % on a periodic response);
  the period ``m`` is recorded: at lambda = 6/5 a response holding both f_L and f_H
  repeats after the common period, m = 5, and is periodic in this strict sense. Else
  *quasi-periodic* if the identified combination lines carry at least
  ``quasi_fraction`` (default 99 %) of the displacement variance (a two-frequency
  torus); else *other* (chaotic or rattling, broadband, a third frequency, or not
  settled).
"""

from __future__ import annotations

import fractions
import json
import math

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr

from .._engine.config import SweepConfig
from .._engine.continuation import _window, phase_rates, run_branch, solve_window, start_state, state_field
from .._params.groups import Params
from .._params.spec import default_speeds
from .._results.dataset import VARIABLES, provenance_attrs
from .._physics.rotor import N_DOF, rotor_rhs, speed_case
from .._engine.status import Status
from .._engine.schedule import check_physics, check_speeds, make_schedule
from .._params.batch import as_batch
from .._engine.x64 import float64

__all__ = [
    "analyze_point",
    "classify_response",
    "commensurate_ratio",
    "line_label",
    "DEFAULT_SPEEDS",
    "RESPONSE_TYPES",
]

#: The paper's (and the package's default) LP speed grid, rad/s.
DEFAULT_SPEEDS = default_speeds()

#: Values of ``response_type``.
RESPONSE_TYPES = ("periodic", "quasi-periodic", "other")

#: Time-history signals of the state: name -> (state index, units, long_name).
_STATE_SIGNALS = {
    "x1": (0, "m", "LP rotor displacement x1 (vertical)"),
    "y1": (1, "m", "LP rotor displacement y1 (horizontal)"),
    "theta_x": (2, "rad", "LP rotor tilt theta_x"),
    "theta_y": (3, "rad", "LP rotor tilt theta_y"),
    "x2": (4, "m", "HP rotor displacement x2 (vertical)"),
    "y2": (5, "m", "HP rotor displacement y2 (horizontal)"),
    "phi_x": (6, "rad", "HP rotor tilt phi_x"),
    "phi_y": (7, "rad", "HP rotor tilt phi_y"),
}
_FORCE_SIGNALS = {
    "Fx": ("N", "bearing restoring force on the HP rotor, x (vertical), Eq. 2"),
    "Fy": ("N", "bearing restoring force on the HP rotor, y (horizontal), Eq. 2"),
}
#: Signals whose spectra and lines are computed.
SPECTRAL_SIGNALS = ("x1", "y1", "x2", "y2", "Fx", "Fy")
_DISPLACEMENTS = ("x1", "y1", "x2", "y2")
#: Translational dofs of the Poincare sections, with their state indices.
_SECTION_DOFS = {"x1": 0, "y1": 1, "x2": 4, "y2": 5}

_BH4 = (0.35875, 0.48829, 0.14128, 0.01168)
_MAX_PERIOD = 24
_MATCH_BINS = 1.5
_LOBE_BINS = 4  # half the main lobe of the 4-term Blackman-Harris window
_FLOOR_BINS = 32


# -- small helpers, public ------------------------------------------------------------
def commensurate_ratio(lam, max_denominator: int = 12, rtol: float = 1e-9):
    """``(p, q)`` with ``|lam| = p / q`` in lowest terms and ``q <= max_denominator``,
    or ``None`` where lambda is not such a ratio (to ``rtol``).

    One common period (the time after which both unbalance forces repeat) is ``q`` LP
    revolutions = ``p`` HP revolutions: lambda = 1.2 gives ``(6, 5)``.
    """
    lam = abs(float(lam))
    if not math.isfinite(lam) or lam == 0:
        return None
    frac = fractions.Fraction(lam).limit_denominator(max_denominator)
    if abs(float(frac) - lam) <= rtol * lam:
        return frac.numerator, frac.denominator
    return None


def line_label(p: int, q: int) -> str:
    """Label of the combination frequency ``p f_L + q f_H``, the paper's way:
    ``"f_H"``, ``"2f_H - f_L"``, ``"3f_H - 2f_L"``, ``"f_H + f_L"``, ``"2f_L - f_H"``."""

    def term(n, name):
        return f"{'' if abs(n) == 1 else abs(n)}{name}"

    if p == 0 and q == 0:
        return "0"
    if q == 0:
        return ("-" if p < 0 else "") + term(p, "f_L")
    if p == 0:
        return ("-" if q < 0 else "") + term(q, "f_H")
    if q > 0:  # HP term first (the paper's order)
        return f"{term(q, 'f_H')} {'+' if p > 0 else '-'} {term(p, 'f_L')}"
    if p > 0:
        return f"{term(p, 'f_L')} - {term(q, 'f_H')}"
    return f"-{term(q, 'f_H')} - {term(p, 'f_L')}"


# -- the continuation to the point ----------------------------------------------------
def _path_scan(params: Params, path_schedule, n_max: int, amplitude_bound: float):
    """The continuation over the visiting order ``path_schedule`` (one speed per
    element): ``(start_carry, carries)``, the carry before the first speed and after
    each speed, so that any point of the path can be resumed."""

    def body(carry, sched):
        one = tuple(s[None] for s in sched)
        carry, _ = run_branch(params, one, n_max, amplitude_bound, carry)
        return carry, carry

    carry0 = start_state(params, n_max)
    _, carries = jax.lax.scan(body, carry0, path_schedule)
    return carry0, carries


_path_scan_jit = jax.jit(_path_scan, static_argnames=("n_max", "amplitude_bound"))


def _settled_window(params: Params, carry, omega1, n_settle, dt_settle, n_steps, dt, save_tau,
                    hp_tau, n_max: int):
    """The sweep's settle window at ``omega1`` (the continuation's own ``_window``),
    then ``n_steps`` RK4 steps of ``dt`` with the state saved at ``save_tau`` (on
    steps) and at ``hp_tau``; time in steps (``tau = t / dt``) as in the
    continuation. The bearing force of Eq. (2) is evaluated on the saved states."""
    y, phase, _ = carry
    case = speed_case(params, omega1, phase, n_max)
    y, _, fail_s = _window(state_field, y, n_settle, dt_settle, case)
    phase = jnp.mod(phase + phase_rates(case) * (n_settle * dt_settle), 2 * jnp.pi)
    case = speed_case(params, omega1, phase, n_max)
    saveat = diffrax.SaveAt(subs=[diffrax.SubSaveAt(ts=save_tau), diffrax.SubSaveAt(ts=hp_tau)])
    sol = solve_window(state_field, y, n_steps, dt, case, saveat=saveat)
    ys, ys_hp = sol.ys
    _, Fx, Fy, n_contact = jax.vmap(lambda tau, y: rotor_rhs(tau * dt, y, case))(save_tau, ys)
    failed = fail_s | (sol.result != diffrax.RESULTS.successful)
    return ys, ys_hp, Fx, Fy, n_contact, phase, failed


_settled_window_jit = jax.jit(_settled_window, static_argnames=("n_max",))


# -- analysis of a recorded window ------------------------------------------------------
def _blackman_harris(n: int) -> np.ndarray:
    x = 2 * np.pi * np.arange(n) / n  # periodic form: the window tiles the record
    a0, a1, a2, a3 = _BH4
    return a0 - a1 * np.cos(x) + a2 * np.cos(2 * x) - a3 * np.cos(3 * x)


def _amplitude_spectrum(x: np.ndarray, w: np.ndarray) -> np.ndarray:
    spec = np.abs(np.fft.rfft((x - x.mean()) * w)) * 2.0 / w.sum()
    spec[0] = 0.0
    return spec


def _candidates(f_L: float, f_H: float, max_order: int, f_max: float, df: float):
    """Combination frequencies ``p f_L + q f_H`` in (0, f_max), lowest order first,
    coincident ones (within a quarter bin) kept once with their lowest order."""
    combos = []
    for p in range(-max_order, max_order + 1):
        for q in range(-max_order, max_order + 1):
            if 0 < abs(p) + abs(q) <= max_order:
                f = p * f_L + q * f_H
                if 0.5 * df < f < f_max:
                    combos.append((abs(p) + abs(q), abs(q), -q, -p, f, p, q))
    combos.sort()
    kept: list[tuple[float, int, int]] = []
    for *_, f, p, q in combos:
        if all(abs(f - g) > 0.25 * df for g, _, _ in kept):
            kept.append((f, p, q))
    return kept


def _peaks(spec: np.ndarray, rel: float, prominence: float) -> np.ndarray:
    """Bins of the lines of a spectrum: local maxima at least ``rel`` of the highest
    and ``prominence`` times the local floor (the median over +-32 bins outside the
    peak's own +-4-bin main lobe), so that a broadband floor's ripple is no line."""
    inner = spec[1:-1]
    is_peak = (inner > spec[:-2]) & (inner >= spec[2:])
    idx = np.nonzero(is_peak)[0] + 1
    if idx.size == 0:
        return idx
    top = spec[idx].max()
    if top <= 0:
        return idx[:0]
    idx = idx[spec[idx] >= rel * top]
    keep = []
    for k in idx:
        near = np.r_[spec[max(1, k - _FLOOR_BINS) : max(1, k - _LOBE_BINS)],
                     spec[k + _LOBE_BINS + 1 : k + _FLOOR_BINS + 1]]
        if near.size == 0 or spec[k] >= prominence * np.median(near):
            keep.append(k)
    return np.array(keep, dtype=int)


def _harmonic_fit(t: np.ndarray, signals: dict, freqs: np.ndarray) -> dict:
    """Least-squares amplitudes of sinusoids at ``freqs`` (Hz) in each signal."""
    if freqs.size == 0:
        return {k: np.zeros(0) for k in signals}
    arg = 2 * np.pi * t[:, None] * freqs[None, :]
    A = np.concatenate([np.ones((t.size, 1)), np.cos(arg), np.sin(arg)], axis=1)
    Y = np.stack([signals[k] for k in signals], axis=1)
    coef, *_ = np.linalg.lstsq(A, Y, rcond=None)
    n = freqs.size
    amp = np.hypot(coef[1 : n + 1], coef[n + 1 :])
    return {k: amp[:, i] for i, k in enumerate(signals)}


def _identify_lines(t, signals, spectra, df, f_L, f_H, *, max_order, threshold, prominence, max_lines):
    f_max = 0.5 / (t[1] - t[0])
    cands = _candidates(f_L, f_H, max_order, f_max, df)
    cand_f = np.array([c[0] for c in cands])
    identified: dict[tuple[int, int], float] = {}
    unidentified: dict[int, dict[str, float]] = {}
    for name, spec in spectra.items():
        for k in _peaks(spec, threshold, prominence):
            f = k * df
            j = int(np.argmin(np.abs(cand_f - f))) if cand_f.size else -1
            if j >= 0 and abs(cand_f[j] - f) <= _MATCH_BINS * df:
                identified[(cands[j][1], cands[j][2])] = cands[j][0]
            else:
                unidentified.setdefault(int(k), {})[name] = spec[k]
    keys = sorted(identified, key=lambda pq: identified[pq])
    freqs = np.array([identified[pq] for pq in keys])
    fitted = _harmonic_fit(t, signals, freqs)
    rows = []
    for i, (p, q) in enumerate(keys):
        rows.append(dict(frequency=freqs[i], p=p, q=q, label=line_label(p, q), identified=True,
                         amps={n: fitted[n][i] for n in signals}))
    for k, amps in unidentified.items():
        # a peak no combination explains: its amplitude as the spectrum reads it
        rows.append(dict(frequency=k * df, p=0, q=0, label="?", identified=False,
                         amps={n: spectra[n][k] for n in signals}))
    # rank by the largest share of any signal's strongest line
    top = {n: max([r["amps"][n] for r in rows], default=0.0) or 1.0 for n in signals}
    for r in rows:
        r["weight"] = max(r["amps"][n] / top[n] for n in signals)
    # identified lines first, each group by weight; unidentified ones fill what is left
    rows.sort(key=lambda r: (not r["identified"], -r["weight"]))
    rows = rows[:max_lines]
    power = {n: sum(0.5 * r["amps"][n] ** 2 for r in rows if r["identified"]) for n in signals}
    return rows, power


def _count_points(points: np.ndarray, tol: float) -> int:
    """Number of visibly distinct points of a section (greedy clustering at ``tol``)."""
    centres = points[:0]
    for pt in points:
        if centres.shape[0] == 0 or np.min(np.linalg.norm(centres - pt, axis=1)) > tol:
            centres = np.concatenate([centres, pt[None]])
    return int(centres.shape[0])


def _return_errors(section: np.ndarray, scale: float, max_period: int) -> np.ndarray:
    """``e[m-1] = max_k |P(k+m) - P(k)| / scale`` for ``m = 1..max_period``."""
    K = section.shape[0]
    out = []
    for m in range(1, max_period + 1):
        if K - m < 3:
            break
        out.append(np.max(np.linalg.norm(section[m:] - section[:-m], axis=1)) / scale)
    return np.array(out)


def _classify(section, scale, line_fraction, *, period_tol, quasi_fraction):
    """``(response_type, period_revolutions, return_errors)``; the errors are over the
    lags ``m = 1..min(24, K // 3)`` of a section of ``K`` revolutions."""
    lags = min(_MAX_PERIOD, section.shape[0] // 3)
    if not np.isfinite(scale) or not np.all(np.isfinite(section)):
        return "other", 0, np.full(lags, np.nan)
    if scale == 0:
        return "periodic", 1, np.zeros(lags)
    errors = _return_errors(section, scale, lags)
    hits = np.nonzero(errors <= period_tol)[0]
    if hits.size:
        return "periodic", int(hits[0]) + 1, errors
    if line_fraction >= quasi_fraction:
        return "quasi-periodic", 0, errors
    return "other", 0, errors


def classify_response(ds: xr.Dataset, *, period_tol: float | None = None,
                      quasi_fraction: float | None = None) -> str:
    """Periodic / quasi-periodic / other, from a point dataset's Poincare section
    (once per LP revolution) and its identified spectral lines.

    *periodic*: the section (displacements and velocities/omega_1 of both rotors)
    repeats after ``m <= 24`` LP revolutions within ``period_tol`` of the RMS
    displacement; *quasi-periodic*: it does not, but the combination lines
    ``p f_L + q f_H`` carry at least ``quasi_fraction`` of the displacement variance;
    *other*: neither. Defaults: the thresholds the dataset was made with.
    """
    if "branch" in ds.dims:
        raise ValueError("classify_response: select one branch first (ds.sel(branch=...)).")
    cfg = json.loads(ds.attrs["classifier"])
    period_tol = cfg["period_tol"] if period_tol is None else period_tol
    quasi_fraction = cfg["quasi_fraction"] if quasi_fraction is None else quasi_fraction
    section, scale = _section_matrix(ds)
    kind, _, _ = _classify(section, scale, float(ds["line_power_fraction"]),
                           period_tol=period_tol, quasi_fraction=quasi_fraction)
    return kind


def _section_matrix(ds: xr.Dataset):
    omega1 = float(ds["speed"])
    pos = ds["poincare_lp_position"].values
    vel = ds["poincare_lp_velocity"].values / omega1
    scale = math.sqrt(sum(float(ds[n].var()) for n in _DISPLACEMENTS))
    return np.concatenate([pos, vel], axis=1), scale


# -- the public entry point -----------------------------------------------------------
@float64
def analyze_point(
    params: Params,
    speed: float,
    *,
    branch: str = "up",
    speeds=None,
    duration: float | None = None,
    revolutions: int | None = None,
    config: SweepConfig | None = None,
    save_every: int = 1,
    max_order: int = 6,
    line_threshold: float = 0.01,
    line_prominence: float = 4.0,
    max_lines: int = 16,
    period_tol: float = 0.02,
    quasi_fraction: float = 0.99,
) -> xr.Dataset:
    """The response at one LP speed on one branch, recorded and analysed (Figs. 5-8).

    Parameters
    ----------
    params : Params
        One parameter set.
    speed : float (rad/s)
        LP speed omega_1; must be one of ``speeds``.
    branch : {"up", "down", "both"}
        ``"up"``: the run-up over ``speeds`` up to ``speed``; ``"down"``: the whole
        run-up, then the run-down to ``speed``; ``"both"``: both, at the cost of
        ``"down"`` (the run-up passes ``speed`` on its way), with a ``branch`` dim.
    speeds : array-like (rad/s), optional
        The sweep's LP speed grid (strictly increasing), which must hold ``speed``;
        default :data:`DEFAULT_SPEEDS`, 400-1400 rad/s by 10 rad/s, with ``speed``
        inserted where it is not on it (675 rad/s). The branch reached depends on
        the grid: compare with a sweep over the same grid.
    duration : float (s), optional
        Length of the recorded window; rounded up to whole LP revolutions (and
        whole common periods where lambda is rational).
    revolutions : int, optional
        The same in LP revolutions (default 100). Give at most one of the two.
    config : SweepConfig, optional
        The sweep's step rule and windows (the continuation uses them unchanged).
    save_every : int
        Save one state every this many steps (1: every step).
    max_order, line_threshold, line_prominence, max_lines :
        Line identification: combination order ``|p| + |q|``, peak threshold
        relative to a signal's strongest peak (-), peak height over the local
        spectral floor (-), number of lines kept.
    period_tol, quasi_fraction :
        Classifier thresholds (see :func:`classify_response`).

    Returns
    -------
    xarray.Dataset
        ``time`` (s): ``x1, y1, x2, y2`` (m), tilts (rad), ``Fx, Fy`` (N);
        ``revolution``: ``poincare_lp_position/velocity`` (per LP revolution, dofs
        x1, y1, x2, y2); ``hp_revolution``: the same once per HP revolution;
        ``common_period`` (lambda rational only): once per common period;
        ``frequency`` (Hz): ``spectrum_<signal>``; ``line``: ``line_frequency``,
        ``line_label``, ``line_p``, ``line_q``, ``line_identified``,
        ``line_amplitude_<signal>``; 0-d: ``amplitude_lp``, ``amplitude_hp``,
        ``dynamic_load`` (Eq. 3, MODEL.md 3), mean forces and ``stressed_rollers``
        over the window; ``record_amplitude_lp/hp`` and ``record_dynamic_load``
        over its first ``record_revolutions`` LP revolutions (the sweep's record
        window); ``block``: ``block_*``, the same over consecutive windows of that
        length (their scatter shows whether the response is stationary); lag:
        ``poincare_return_error``; ``response_type``, ``period_revolutions``,
        ``line_power_fraction``, ``poincare_points_lp/hp``, ``status``. A 0-d
        ``branch`` coordinate, or a ``branch`` dim for ``"both"``. Provenance attrs
        as :func:`sweep`'s.
    """
    if branch not in ("up", "down", "both"):
        raise ValueError(f"branch: expected 'up', 'down' or 'both', got {branch!r}.")
    config = SweepConfig() if config is None else config
    if not isinstance(config, SweepConfig):
        raise TypeError(f"config: expected SweepConfig, got {type(config).__name__}.")
    if not isinstance(params, Params):
        raise TypeError(f"params: expected Params, got {type(params).__name__}.")
    if params.batch_shape != ():
        raise ValueError("params: analyze_point takes one parameter set, not a batch.")
    speed = float(speed)
    if speeds is None:  # the default grid, with the requested speed on it
        speeds = DEFAULT_SPEEDS
        if not np.any(np.isclose(speeds, speed, rtol=1e-12, atol=1e-9)):
            speeds = np.sort(np.append(speeds, speed))
    speeds = check_speeds(speeds)
    hit = np.nonzero(np.isclose(speeds, speed, rtol=1e-12, atol=1e-9))[0]
    if hit.size == 0:
        near = speeds[np.argsort(np.abs(speeds - speed))[:2]]
        raise ValueError(
            f"speed = {speed} rad/s is not on the speed grid (the continuation reaches a "
            f"branch only at the grid's speeds); nearest: {near.tolist()}."
        )
    i = int(hit[0])
    speed = float(speeds[i])
    if duration is not None and revolutions is not None:
        raise ValueError("give duration or revolutions, not both.")
    for name, v in (("save_every", save_every), ("max_order", max_order), ("max_lines", max_lines)):
        if not isinstance(v, (int, np.integer)) or v < 1:
            raise ValueError(f"{name} = {v!r}: must be an integer >= 1.")
    batch, _ = as_batch(params)
    check_physics(batch)

    b, o = params.bearing, params.operating
    lam = float(o.lam)
    sched = make_schedule(batch, speeds, config)  # the sweep's own windows and steps
    n_settle, dt_settle, n_record, dt_record = (
        sched[k] for k in ("n_settle", "dt_settle", "n_record", "dt_record")
    )
    schedule = (speeds, n_settle.astype(np.float64), dt_settle, n_record.astype(np.float64), dt_record)
    n = speeds.size
    # the visiting order; the target's last visit is replaced by the recorded window
    if branch == "up":
        order, targets = np.arange(i + 1), {"up": i}
    else:
        order = np.concatenate([np.arange(n), np.arange(n - 1, i - 1, -1)])
        targets = {"up": i, "down": order.size - 1} if branch == "both" else {"down": order.size - 1}
    path = tuple(np.asarray(s)[order[:-1]] for s in schedule)
    n_max = int(b.Nb)
    carry0, carries = _path_scan_jit(params, path, n_max=n_max, amplitude_bound=float(config.amplitude_bound))

    def carry_before(j):
        return carry0 if j == 0 else tuple(c[j - 1] for c in carries)

    # the recorded window: the sweep's record window at this speed, made longer
    ratio = commensurate_ratio(lam)
    T_L = 2 * np.pi / speed
    per_common = ratio[1] if ratio else 1
    if duration is not None:
        if not (math.isfinite(duration) and duration > 0):
            raise ValueError(f"duration = {duration!r}: must be a finite number > 0 (s).")
        revs = math.ceil(duration / T_L - 1e-9)
    else:
        revs = 100 if revolutions is None else int(revolutions)
    revs = per_common * math.ceil(revs / per_common)
    if revs < 3 * per_common or revs < 6:
        raise ValueError(f"the window must hold at least 6 LP revolutions and 3 common periods; got {revs}.")
    R = config.record_revolutions
    if int(n_record[i]) % R == 0 and (int(n_record[i]) // R) % save_every == 0:
        n_rev = int(n_record[i]) // R  # the sweep's own record step
    else:
        n_rev = save_every * math.ceil(T_L / (float(dt_record[i]) * save_every) - 1e-9)
    dt = T_L / n_rev
    n_steps = revs * n_rev
    save_tau = np.arange(0, n_steps, save_every, dtype=np.float64)
    T_H = 2 * np.pi / abs(lam * speed)
    n_hp = int(math.floor(revs * T_L / T_H + 1e-9))
    hp_tau = np.arange(n_hp, dtype=np.float64) * (T_H / dt)

    window = dict(revs=revs, n_rev=n_rev, dt=dt, save_every=save_every, ratio=ratio,
                  record_revolutions=R, max_order=max_order, line_threshold=line_threshold,
                  line_prominence=line_prominence,
                  max_lines=max_lines, period_tol=period_tol, quasi_fraction=quasi_fraction,
                  speeds=speeds)
    results = []
    for name, j in targets.items():
        carry = carry_before(j)
        ys, ys_hp, Fx, Fy, n_c, phase, failed = _settled_window_jit(
            params, carry, speed, float(n_settle[i]), float(dt_settle[i]), float(n_steps), dt,
            save_tau, hp_tau, n_max=n_max,
        )
        ys = np.asarray(ys)
        status = int(carry[2]) | (int(Status.SOLVER_FAILED) if bool(failed) else 0)
        if not np.all(np.isfinite(ys)):
            status |= int(Status.NONFINITE)
        results.append(
            _point_dataset(
                params, config, speed, name, ys, np.asarray(ys_hp), np.asarray(Fx),
                np.asarray(Fy), np.asarray(n_c), save_tau * dt, window, status,
            )
        )
    if len(results) == 1:
        return results[0]
    return _concat_branches(results)


def _point_dataset(params, config, speed, branch, ys, ys_hp, Fx, Fy, n_contact, t, window,
                   status):
    speeds = window["speeds"]
    lam = float(params.operating.lam)
    f_L = speed / (2 * np.pi)
    f_H = abs(lam) * f_L
    N = t.size
    dt_save = t[1] - t[0]
    df = 1.0 / (N * dt_save)
    signals = {name: ys[:, idx] for name, (idx, _, _) in _STATE_SIGNALS.items()}
    signals["Fx"], signals["Fy"] = Fx, Fy
    spectral = {name: signals[name] for name in SPECTRAL_SIGNALS}
    w = _blackman_harris(N)
    spectra = {name: _amplitude_spectrum(x, w) for name, x in spectral.items()}
    rows, power = _identify_lines(
        t, spectral, spectra, df, f_L, f_H, max_order=window["max_order"],
        threshold=window["line_threshold"], prominence=window["line_prominence"],
        max_lines=window["max_lines"],
    )

    var = {name: float(np.var(x)) for name, x in spectral.items()}
    disp_var = sum(var[n] for n in _DISPLACEMENTS)
    line_fraction = sum(power[n] for n in _DISPLACEMENTS) / disp_var if disp_var > 0 else 1.0

    # Poincare sections: every LP revolution ends on a saved step
    stride = window["n_rev"] // window["save_every"]
    lp = ys[::stride]
    dof_idx = list(_SECTION_DOFS.values())
    vel_idx = [N_DOF + k for k in dof_idx]
    scale = math.sqrt(disp_var)
    section = np.concatenate([lp[:, dof_idx], lp[:, vel_idx] / speed], axis=1)
    kind, period, errors = _classify(section, scale, line_fraction, period_tol=window["period_tol"],
                                     quasi_fraction=window["quasi_fraction"])
    visible = 0.01 * scale if scale > 0 else 0.0
    n_points_lp = _count_points(lp[:, dof_idx], visible)
    n_points_hp = _count_points(ys_hp[:, dof_idx], visible)

    data = {}

    def put(name, dims, values, units, long_name):
        data[name] = (dims, values, {"units": units, "long_name": long_name})

    for name, (_, units, long_name) in _STATE_SIGNALS.items():
        put(name, "time", signals[name], units, long_name)
    for name, (units, long_name) in _FORCE_SIGNALS.items():
        put(name, "time", signals[name], units, long_name)
    ratio = window["ratio"]
    sections = {"lp": ("revolution", lp, "LP revolution"), "hp": ("hp_revolution", ys_hp, "HP revolution")}
    if ratio is not None:
        sections["common"] = ("common_period", lp[:: ratio[1]], "common period")
    for key, (dim, states, text) in sections.items():
        put(f"poincare_{key}_position", (dim, "dof"), states[:, dof_idx], "m",
            f"displacement once per {text} (Poincare section)")
        put(f"poincare_{key}_velocity", (dim, "dof"), states[:, vel_idx], "m/s",
            f"velocity once per {text} (Poincare section)")
    for name in SPECTRAL_SIGNALS:
        put(f"spectrum_{name}", "frequency", spectra[name], _unit_of(name),
            f"amplitude spectrum of {name} (Blackman-Harris window)")

    def column(key, dtype):
        return np.array([r[key] for r in rows], dtype=dtype).reshape(len(rows))

    put("line_frequency", "line", column("frequency", np.float64), "Hz", "frequency of the spectral line")
    put("line_p", "line", column("p", np.int64), "-", "multiple p of f_L in p f_L + q f_H")
    put("line_q", "line", column("q", np.int64), "-", "multiple q of f_H in p f_L + q f_H")
    put("line_identified", "line", column("identified", bool), "-", "line identified as p f_L + q f_H")
    for name in SPECTRAL_SIGNALS:
        amps = np.array([r["amps"][name] for r in rows], dtype=np.float64).reshape(len(rows))
        put(f"line_amplitude_{name}", "line", amps, _unit_of(name), f"amplitude of the line in {name}")

    # window statistics, as the sweep defines them (MODEL.md section 3)
    scalars = {
        "amplitude_lp": math.sqrt(var["x1"] + var["y1"]),
        "amplitude_hp": math.sqrt(var["x2"] + var["y2"]),
        "dynamic_load": math.sqrt(var["Fx"] + var["Fy"]),
        "mean_force_x": float(np.mean(Fx)),
        "mean_force_y": float(np.mean(Fy)),
        "stressed_rollers": float(np.mean(n_contact)),
    }
    for name, value in scalars.items():
        units, long_name = VARIABLES[name]
        put(name, (), value, units, f"{long_name}, over the recorded window")
    # the same over blocks as long as the sweep's record window; block 0 *is* it
    R = window["record_revolutions"]
    per_block = R * window["n_rev"] // window["save_every"]
    n_blocks = max(1, N // per_block)
    blocks = {k: [] for k in ("amplitude_lp", "amplitude_hp", "dynamic_load")}
    for k in range(n_blocks):
        sl = slice(k * per_block, min((k + 1) * per_block, N))
        v = {n_: float(np.var(spectral[n_][sl])) for n_ in spectral}
        blocks["amplitude_lp"].append(math.sqrt(v["x1"] + v["y1"]))
        blocks["amplitude_hp"].append(math.sqrt(v["x2"] + v["y2"]))
        blocks["dynamic_load"].append(math.sqrt(v["Fx"] + v["Fy"]))
    for name, values in blocks.items():
        units, long_name = VARIABLES[name]
        put(f"record_{name}", (), values[0], units,
            f"{long_name}, over the sweep's record window at this speed (the window's first {R} LP revolutions)")
        put(f"block_{name}", "block", np.array(values), units,
            f"{long_name}, over consecutive blocks of {R} LP revolutions")
    put("response_type", (), kind, "-", "response type (periodic / quasi-periodic / other)")
    put("period_revolutions", (), np.int64(period), "-", "period of the response in LP revolutions (0: not periodic)")
    put("line_power_fraction", (), line_fraction, "-",
        "share of the displacement variance in the identified combination lines")
    for key, count in (("lp", n_points_lp), ("hp", n_points_hp)):
        put(f"poincare_points_{key}", (), np.int64(count), "-",
            f"visibly distinct points once per {key.upper()} revolution (1 % of the RMS displacement apart)")
    put("poincare_return_error", "lag", errors, "-",
        "max |P(k + lag) - P(k)| of the LP-revolution section over the RMS displacement")
    put("status", (), np.int32(status), "-", "status bit field (0 = ok)")

    coords = {
        "time": ("time", t, {"units": "s", "long_name": "time from the start of the recorded window"}),
        "revolution": ("revolution", np.arange(lp.shape[0]), {"units": "-", "long_name": "LP revolution"}),
        "hp_revolution": ("hp_revolution", np.arange(ys_hp.shape[0]), {"units": "-", "long_name": "HP revolution"}),
        "dof": ("dof", np.array(list(_SECTION_DOFS)), {"long_name": "degree of freedom"}),
        "frequency": ("frequency", np.arange(spectra["x1"].size) * df, {"units": "Hz", "long_name": "frequency"}),
        "line": ("line", np.arange(len(rows)), {"long_name": "spectral line"}),
        "line_label": ("line", column("label", str), {"long_name": "combination p f_L + q f_H"}),
        "block": ("block", np.arange(n_blocks), {"units": "-", "long_name": "block of the sweep's record length"}),
        "lag": ("lag", np.arange(1, errors.size + 1), {"units": "-", "long_name": "lag in LP revolutions"}),
        "speed": ((), speed, {"units": "rad/s", "long_name": "LP rotor speed omega_1"}),
        "branch": ((), branch, {"long_name": "branch (up: run-up, down: run-down)"}),
    }
    if ratio is not None:
        coords["common_period"] = ("common_period", np.arange(sections["common"][1].shape[0]),
                                   {"units": "-", "long_name": "common period"})
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(provenance_attrs(params, config))
    ds["status"].attrs["flag_meanings"] = ds.attrs["status_codes"]
    ds.attrs.update(
        title="dualrotor-jax operating point: time histories, Poincare sections, spectrum (Figs. 5-8)",
        speed_rad_s=speed,
        f_L_Hz=f_L,
        f_H_Hz=f_H,
        speed_ratio=lam,
        common_period=(f"lambda = {ratio[0]}/{ratio[1]}: {ratio[1]} LP revolutions = {ratio[0]} HP revolutions"
                       if ratio else "none (lambda is not a ratio of small integers)"),
        continuation_speeds=np.asarray(speeds, dtype=np.float64),
        continuation=(
            f"the sweep's schedule over {speeds.size} speeds {speeds[0]}..{speeds[-1]} rad/s: "
            f"branch up = run-up to {speed} rad/s; branch down = the whole run-up, then the "
            "run-down to it; then the recorded window at that speed"
        ),
        window=json.dumps({
            "start": "the sweep's settle window at this speed, then its record window made longer",
            "revolutions": window["revs"], "steps_per_revolution": window["n_rev"], "dt_s": window["dt"],
            "save_every": window["save_every"], "duration_s": window["revs"] * 2 * np.pi / speed,
            "record_revolutions": window["record_revolutions"],
        }),
        spectrum="amplitude about the window mean, 4-term Blackman-Harris window normalised by sum(w); "
                 "line amplitudes by a least-squares sinusoid fit at the identified frequencies",
        line_identification=json.dumps({
            "max_order": window["max_order"], "threshold": window["line_threshold"],
            "prominence": window["line_prominence"], "floor_bins": _FLOOR_BINS, "lobe_bins": _LOBE_BINS,
            "match_bins": _MATCH_BINS, "max_lines": window["max_lines"],
        }),
        classifier=json.dumps({
            "period_tol": window["period_tol"], "quasi_fraction": window["quasi_fraction"],
            "max_period_revolutions": _MAX_PERIOD,
        }),
    )
    return ds


def _unit_of(name: str) -> str:
    return _FORCE_SIGNALS[name][0] if name in _FORCE_SIGNALS else _STATE_SIGNALS[name][1]


def _concat_branches(results: list[xr.Dataset]) -> xr.Dataset:
    """Stack branch datasets along ``branch``; the line lists (of different lengths)
    are padded (label ``""``, NaN frequency and amplitudes, not identified)."""
    n = max(ds.sizes["line"] for ds in results)
    padded = []
    for ds in results:
        k = ds.sizes["line"]
        if k < n:
            line_vars = [v for v in ds.variables if "line" in ds[v].dims and v != "line"]
            pad = {}
            for v in line_vars:
                a = ds[v].values
                fill = {"f": np.nan, "i": 0, "b": False, "U": ""}[a.dtype.kind]
                pad[v] = np.concatenate([a, np.full(n - k, fill, dtype=a.dtype)])
            ds = ds.drop_vars(line_vars + ["line"]).assign_coords(line=np.arange(n))
            for v, a in pad.items():
                src = results[0][v] if v in results[0] else None
                ds[v] = ("line", a, dict(src.attrs) if src is not None else {})
            ds = ds.set_coords("line_label")
        padded.append(ds)
    return xr.concat(padded, dim="branch", data_vars="all", coords="different", compat="equals",
                     join="outer", combine_attrs="override")
