"""The public :func:`analyze_point`: one operating point (one LP speed on one branch)
reached by the sweep's continuation, recorded and analysed (the paper's Figs. 5-8).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..._engine.config import SweepConfig
from ..._engine.schedule import WINDOWS, check_physics, check_speeds, make_schedule
from ..._engine.x64 import float64
from ..._params.batch import as_batch
from ..._params.groups import Params
from ..._params.spec import default_speeds
from .classify import ClassifierOptions, classify_recording
from .dataset import concat_branches, operating_point_dataset
from ..._progress import StudyProgress, integration_seconds
from .driver import RecordedWindow, Recording, branch_carries, path_order, plan_recorded_window, record_window
from .signals import SPECTRAL_SIGNALS
from .spectrum import LineOptions, line_spectrum
from .statistics import block_statistics, signal_variances, window_statistics

__all__ = ["analyze_point", "DEFAULT_SPEEDS"]

#: The paper's (and the package's default) LP speed grid, rad/s.
DEFAULT_SPEEDS = default_speeds()

_BRANCHES = ("up", "down", "both")


def _operating_speed_index(speed: float, speeds, allow_out_of_bounds: bool = False) -> tuple[np.ndarray, int]:
    """The continuation's speed grid and the index of the operating point's speed on
    it; the default grid gets ``speed`` inserted where it is not on it."""
    if speeds is None:
        speeds = DEFAULT_SPEEDS
        if not np.any(np.isclose(speeds, speed, rtol=1e-12, atol=1e-9)):
            speeds = np.sort(np.append(speeds, speed))
    speeds = check_speeds(speeds, allow_out_of_bounds=allow_out_of_bounds)
    hit = np.nonzero(np.isclose(speeds, speed, rtol=1e-12, atol=1e-9))[0]
    if hit.size == 0:
        near = speeds[np.argsort(np.abs(speeds - speed))[:2]]
        raise ValueError(
            f"speed = {speed} rad/s is not on the speed grid (the continuation reaches a "
            f"branch only at the grid's speeds); nearest: {near.tolist()}."
        )
    return speeds, int(hit[0])


def _check_arguments(params, branch, config, duration, revolutions, counts: dict) -> SweepConfig:
    """Validate what can be validated before the grid; the config, defaulted."""
    if branch not in _BRANCHES:
        raise ValueError(f"branch: expected 'up', 'down' or 'both', got {branch!r}.")
    config = SweepConfig() if config is None else config
    if not isinstance(config, SweepConfig):
        raise TypeError(f"config: expected SweepConfig, got {type(config).__name__}.")
    if not isinstance(params, Params):
        raise TypeError(f"params: expected Params, got {type(params).__name__}.")
    if params.batch_shape != ():
        raise ValueError("params: analyze_point takes one parameter set, not a batch.")
    if duration is not None and revolutions is not None:
        raise ValueError("give duration or revolutions, not both.")
    for name, v in counts.items():
        if not isinstance(v, (int, np.integer)) or v < 1:
            raise ValueError(f"{name} = {v!r}: must be an integer >= 1.")
    return config


def _continuation_schedule(params: Params, speeds: np.ndarray, config: SweepConfig):
    """The sweep's own windows and steps over ``speeds``: ``(omega1, n_settle,
    dt_settle, n_record, dt_record)``, step counts as floats."""
    batch, _ = as_batch(params)
    check_physics(batch)
    sched = make_schedule(batch, speeds, config)
    # one parameter set: its own windows, (speeds, 1) -> over speeds
    n_settle, dt_settle, n_record, dt_record = (sched[k][:, 0] for k in WINDOWS)
    return speeds, n_settle.astype(np.float64), dt_settle, n_record.astype(np.float64), dt_record


def _analyse_branch(params: Params, config: SweepConfig, branch: str, speeds: np.ndarray,
                    window: RecordedWindow, recording: Recording, lines: LineOptions,
                    classifier: ClassifierOptions) -> xr.Dataset:
    """Spectrum, lines, statistics and response type of one branch's recording."""
    signals = recording.signals()
    spectral = {name: signals[name] for name in SPECTRAL_SIGNALS}
    spectrum = line_spectrum(recording.time, spectral, window.f_L, window.f_H, lines)
    variances = signal_variances(spectral)
    response = classify_recording(recording.states[:: window.revolution_stride], recording.hp_states,
                                  window.speed, variances, spectrum.line_power, classifier)
    return operating_point_dataset(
        params, config, branch, speeds, window=window, recording=recording, spectrum=spectrum,
        statistics=window_statistics(variances, recording.Fx, recording.Fy, recording.n_contact),
        blocks=block_statistics(spectral, window.block_samples), response=response, lines=lines,
        classifier=classifier,
    )


def _progress(enabled: bool, schedule: tuple, i: int, branch: str, window: RecordedWindow) -> StudyProgress:
    """The progress of the continuation to speed ``i`` of ``schedule`` on ``branch``
    (one step per visited speed) and of the recorded window of each branch."""
    order, visits = path_order(schedule[0].size, i, branch)
    path = order[:-1]
    member_steps = (schedule[1][path] + schedule[3][path]).sum() + len(visits) * (window.n_settle + window.n_steps)
    return StudyProgress(1, path.size + len(visits), enabled=enabled, desc="operating point", members=1,
                         estimate_s=integration_seconds(member_steps, 1, 1) if enabled else None)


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
    progress: bool = False,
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
    progress : bool
        Progress on stderr (:mod:`dualrotor_jax._progress`): the compile, then the
        speeds of the continuation and the recorded window(s), with an ETA; a bar on
        a terminal and in Jupyter, else lines at least every 30 s (default off).

    Returns
    -------
    xarray.Dataset
        ``time`` (s): ``x1, y1, x2, y2`` (m), tilts (rad), ``Fx, Fy`` (N);
        ``revolution``: ``poincare_lp_position/velocity`` (per LP revolution, dofs
        x1, y1, x2, y2); ``hp_revolution``: the same once per HP revolution;
        ``common_period`` (lambda rational only): once per common period;
        ``frequency`` (rad/s): ``spectrum_<signal>``; ``line``: ``line_frequency``,
        ``line_label``, ``line_p``, ``line_q``, ``line_identified``,
        ``line_amplitude_<signal>``; 0-d: ``amplitude_lp``, ``amplitude_hp``,
        ``dynamic_load`` (Eq. 3, docs/model.md 3), mean forces and ``stressed_rollers``
        over the window; ``record_amplitude_lp/hp`` and ``record_dynamic_load``
        over its first ``record_revolutions`` LP revolutions (the sweep's record
        window); ``block``: ``block_*``, the same over consecutive windows of that
        length (their scatter shows whether the response is stationary); lag:
        ``poincare_return_error``; ``response_type``, ``period_revolutions``,
        ``line_power_fraction``, ``poincare_points_lp/hp``, ``status``. A 0-d
        ``branch`` coordinate, or a ``branch`` dim for ``"both"``. Provenance attrs
        as :func:`sweep`'s.
    """
    counts = {"save_every": save_every, "max_order": max_order, "max_lines": max_lines}
    config = _check_arguments(params, branch, config, duration, revolutions, counts)
    speeds, i = _operating_speed_index(float(speed), speeds, params.allow_out_of_bounds)
    speed = float(speeds[i])
    schedule = _continuation_schedule(params, speeds, config)
    # planned before anything is compiled, so that a bad window fails at once
    window = plan_recorded_window(speed, float(params.operating.lam), tuple(s[i] for s in schedule), config,
                                  duration=duration, revolutions=revolutions, save_every=save_every)
    lines = LineOptions(max_order, line_threshold, line_prominence, max_lines)
    classifier = ClassifierOptions(period_tol, quasi_fraction)
    with _progress(progress, schedule, i, branch, window) as bar:
        recordings = {name: record_window(params, carry, window, progress=bar)
                      for name, carry in branch_carries(params, schedule, i, branch, config.amplitude_bound,
                                                        progress=bar).items()}
    results = [_analyse_branch(params, config, name, speeds, window, recording, lines, classifier)
               for name, recording in recordings.items()]
    return results[0] if len(results) == 1 else concat_branches(results)
