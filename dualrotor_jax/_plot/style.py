"""The package's figure style: a colour-blind-safe palette with contrast on white, and
one look for each sweep direction.

The palette is Okabe and Ito's (2008) without its yellow, which is too light on
white: seven hues that stay apart for the common colour-vision deficiencies. A
figure with more lines than hues repeats them with a second marker.
"""

from __future__ import annotations

__all__ = ["PALETTE", "MARKERS", "DIRECTION", "colour", "marker"]

#: Okabe-Ito: blue, vermillion, bluish green, reddish purple, orange, sky blue, black.
PALETTE = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000")
#: Markers of the second, third ... round through the palette.
MARKERS = (None, "o", "s", "^", "D")

#: How a direction looks where one curve per direction is drawn (colour and line
#: style both differ, so the pair reads in grey print too), and its name.
DIRECTION = {
    "up": dict(color=PALETTE[0], ls="-", lw=1.6, label="run-up"),
    "down": dict(color=PALETTE[1], ls="--", lw=1.6, label="run-down"),
}
#: Line styles of the directions where colours stand for grid points.
DIRECTION_LINE = {"up": "-", "down": "--"}


def colour(i: int) -> str:
    """The ``i``-th colour of the palette (cycling)."""
    return PALETTE[i % len(PALETTE)]


def marker(i: int):
    """The marker of the ``i``-th line: none for the first round of the palette."""
    return MARKERS[(i // len(PALETTE)) % len(MARKERS)]
