"""Legibility of a figure's text: no text over another text, none cut off at the edge.

:func:`text_problems` draws a figure and compares the screen boxes
(``Text.get_window_extent``) of every text it shows: titles, axis labels, the tick
labels actually drawn, legend entries, annotations (their text, not their arrow),
colour bar labels and figure notes. The tests run it on every figure the package
draws, and the figure script on the figures it writes.
"""

from __future__ import annotations

from matplotlib.text import Text

__all__ = ["figure_texts", "text_problems"]

#: Overlap (pixels, both ways) that counts: glyph boxes of neighbours may touch.
_TOLERANCE = 1.0


def _axes_texts(ax) -> list[Text]:
    out = [ax.title, ax._left_title, ax._right_title, ax.xaxis.label, ax.yaxis.label,
           ax.xaxis.get_offset_text(), ax.yaxis.get_offset_text()]
    for axis in (ax.xaxis, ax.yaxis):
        for tick in axis._update_ticks():  # the ticks in the view: those drawn
            out += [t for t in (tick.label1, tick.label2) if t.get_visible()]
    out += list(ax.texts)
    legend = ax.get_legend()
    if legend is not None and legend.get_visible():
        out += list(legend.get_texts()) + [legend.get_title()]
    return out


def figure_texts(fig) -> list[Text]:
    """Every non-empty visible text a drawn figure shows."""
    texts = list(fig.texts)
    if getattr(fig, "_suptitle", None) is not None:
        texts.append(fig._suptitle)
    for legend in fig.legends:
        texts += list(legend.get_texts()) + [legend.get_title()]
    for ax in fig.axes:
        if ax.get_visible() and ax.axison:
            texts += _axes_texts(ax)
        elif ax.get_visible():
            texts += [ax.title] + list(ax.texts)
    unique = list({id(t): t for t in texts}.values())  # a suptitle is also one of fig.texts
    return [t for t in unique if t.get_visible() and t.get_text().strip()]


def _box(text: Text, renderer):
    return Text.get_window_extent(text, renderer)  # the text alone, not an annotation's arrow


def text_problems(fig) -> list[str]:
    """What makes ``fig`` hard to read, one line per problem: a text that reaches
    outside the figure, or two texts whose boxes overlap. Empty where it is legible."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    frame = fig.bbox
    boxes = [(t, _box(t, renderer)) for t in figure_texts(fig)]
    problems = []
    for t, b in boxes:
        if (b.x0 < frame.x0 - _TOLERANCE or b.y0 < frame.y0 - _TOLERANCE
                or b.x1 > frame.x1 + _TOLERANCE or b.y1 > frame.y1 + _TOLERANCE):
            problems.append(f"clipped: {t.get_text()!r} at {b.bounds} outside the figure {frame.bounds}")
    for i, (t, b) in enumerate(boxes):
        for u, c in boxes[i + 1:]:
            w = min(b.x1, c.x1) - max(b.x0, c.x0)
            h = min(b.y1, c.y1) - max(b.y0, c.y0)
            if w > _TOLERANCE and h > _TOLERANCE:
                problems.append(f"overlap: {t.get_text()!r} and {u.get_text()!r}")
    return problems
