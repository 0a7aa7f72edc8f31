"""The spectrum of an operating point's recorded window and its combination lines
``p f_L + q f_H`` (f_L = omega_1 / 2 pi, f_H = |lambda| f_L), the paper's Fig. 8.

- **Spectrum.** Amplitude spectrum of each signal about its window mean, with the
  4-term Blackman-Harris window (side lobes below -92 dB, so a line's leakage never
  passes for a line of its own), normalised by ``sum(w)``: a line on a bin reads its
  amplitude.
- **Lines.** Spectral peaks at least ``threshold`` of a signal's largest peak and
  ``prominence`` times the local floor are matched, within 1.5 bins, to
  ``p f_L + q f_H`` with ``|p| + |q| <= max_order``, the lowest order winning where
  lambda is rational and combinations coincide; unmatched peaks are kept after the
  identified ones, labelled ``"?"`` (a peak at no combination of order up to
  ``max_order``: a higher harmonic, a roller-passing or a sub-harmonic line). Line amplitudes are then measured by a
  least-squares fit of sinusoids at the identified frequencies (exact for any window
  length).
"""

from __future__ import annotations

import dataclasses
import fractions
import json
import math

import numpy as np

__all__ = [
    "commensurate_ratio",
    "line_label",
    "LineOptions",
    "Spectrum",
    "line_spectrum",
]

_BH4 = (0.35875, 0.48829, 0.14128, 0.01168)
_MATCH_BINS = 1.5
_LOBE_BINS = 4  # half the main lobe of the 4-term Blackman-Harris window
_FLOOR_BINS = 32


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


@dataclasses.dataclass(frozen=True)
class LineOptions:
    """How lines are found: combination order ``|p| + |q| <= max_order``; a peak at
    least ``threshold`` (-) of its signal's strongest peak and ``prominence`` (-)
    times the local spectral floor; ``max_lines`` lines kept."""

    max_order: int = 6
    threshold: float = 0.01
    prominence: float = 4.0
    max_lines: int = 16

    def record(self) -> str:
        """The options and the fixed bin widths, as JSON (the dataset's attrs)."""
        return json.dumps({
            "max_order": self.max_order, "threshold": self.threshold,
            "prominence": self.prominence, "floor_bins": _FLOOR_BINS, "lobe_bins": _LOBE_BINS,
            "match_bins": _MATCH_BINS, "max_lines": self.max_lines,
        })


@dataclasses.dataclass(frozen=True)
class Spectrum:
    """The spectra and lines of a recorded window.

    ``frequency_step`` (rad/s): the bin width ``2 pi / (N dt)``; ``amplitudes``: per
    signal, the amplitude spectrum on bins ``k * frequency_step`` (the signal's units);
    ``lines``: rows ``frequency`` (rad/s), ``p``, ``q``, ``label``, ``identified``,
    ``amps`` (per signal), ``weight``, identified lines first; ``line_power``: per
    signal, the variance the identified lines carry (``sum a^2 / 2``).
    """

    frequency_step: float
    amplitudes: dict
    lines: list
    line_power: dict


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


def _match_peaks(spectra: dict, cands: list, df: float, options: LineOptions):
    """The peaks of every spectrum, matched to the candidate combinations:
    ``identified`` maps ``(p, q)`` to its frequency (Hz); ``unidentified`` maps a
    peak's bin to its height in the signals that show it."""
    cand_f = np.array([c[0] for c in cands])
    identified: dict[tuple[int, int], float] = {}
    unidentified: dict[int, dict[str, float]] = {}
    for name, spec in spectra.items():
        for k in _peaks(spec, options.threshold, options.prominence):
            f = k * df
            j = int(np.argmin(np.abs(cand_f - f))) if cand_f.size else -1
            if j >= 0 and abs(cand_f[j] - f) <= _MATCH_BINS * df:
                identified[(cands[j][1], cands[j][2])] = cands[j][0]
            else:
                unidentified.setdefault(int(k), {})[name] = spec[k]
    return identified, unidentified


def _identify_lines(t, signals, spectra, df, f_L, f_H, options: LineOptions):
    """The line rows of :class:`Spectrum`, and the variance of each signal in its
    identified lines."""
    f_max = 0.5 / (t[1] - t[0])
    cands = _candidates(f_L, f_H, options.max_order, f_max, df)
    identified, unidentified = _match_peaks(spectra, cands, df, options)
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
    rows = rows[: options.max_lines]
    power = {n: sum(0.5 * r["amps"][n] ** 2 for r in rows if r["identified"]) for n in signals}
    return rows, power


def line_spectrum(t: np.ndarray, signals: dict, f_L: float, f_H: float, options: LineOptions) -> Spectrum:
    """Spectra and combination lines of ``signals`` sampled at the uniform times ``t``
    (s), for the LP and HP rotation frequencies ``f_L`` and ``f_H`` (Hz); the bins and
    line frequencies of the result are angular frequencies (rad/s), the package's one
    unit of speeds and frequencies."""
    N = t.size
    df = 1.0 / (N * (t[1] - t[0]))
    w = _blackman_harris(N)
    spectra = {name: _amplitude_spectrum(x, w) for name, x in signals.items()}
    rows, power = _identify_lines(t, signals, spectra, df, f_L, f_H, options)
    for row in rows:  # cycles/s -> rad/s at the boundary; the matching above is in Hz
        row["frequency"] = 2 * math.pi * row["frequency"]
    return Spectrum(2 * math.pi * df, spectra, rows, power)
