"""One operating point in depth: time histories, orbit, Poincare sections, spectrum
and bearing forces at one LP speed on a chosen branch (the paper's Figs. 5-8).

An *operating point* is one LP speed on one branch (run-up or run-down) of the
sweep's continuation. The room, one concept a module, in the order data flows:

- :mod:`.driver`: the JAX driver. The continuation to the operating point with the
  engine's own pieces (``run_branch``, ``settle_window``, ``solve_window``), then the
  recorded window there (its plan, :class:`~.driver.RecordedWindow`, and its
  trajectory, :class:`~.driver.Recording`).
- :mod:`.signals`: the recorded signals, their units, which of them are analysed.
- :mod:`.spectrum`: Blackman-Harris amplitude spectra, peaks, combination lines
  ``p f_L + q f_H`` (:func:`line_label`, :func:`commensurate_ratio`), harmonic fit.
- :mod:`.statistics`: the sweep's window statistics (Eq. 3) over the window and
  its blocks.
- :mod:`.classify`: Poincare sections and the response type
  (:func:`classify_response`).
- :mod:`.dataset`: the xarray result, and the branches stacked.
- :mod:`.analyze`: the public :func:`analyze_point`, which runs them in turn.

Every choice is an option of :func:`analyze_point`; each module's docstring states
its own (window, spectrum, lines, classifier).
"""

from .analyze import DEFAULT_SPEEDS as DEFAULT_SPEEDS
from .analyze import analyze_point as analyze_point
from .classify import RESPONSE_TYPES as RESPONSE_TYPES
from .classify import classify_response as classify_response
from .spectrum import commensurate_ratio as commensurate_ratio
from .spectrum import line_label as line_label

__all__ = [
    "analyze_point",
    "classify_response",
    "commensurate_ratio",
    "line_label",
    "DEFAULT_SPEEDS",
    "RESPONSE_TYPES",
]
