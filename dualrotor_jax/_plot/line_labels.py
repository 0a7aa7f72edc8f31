"""Labels of spectral lines (``p f_L + q f_H``) that never overlap.

Combination lines crowd: at lambda = 1.2, ``f_H - f_L`` and ``f_L`` are 0.2 f_L apart.
Labels are placed after the figure's layout has settled (so their positions on screen
are final), strongest line first, each at the lowest of a few heights above its line
where its box meets no box placed before it; a label with no free height is left out
rather than drawn over another. Labels take no part in the layout, which so stays
where it settled.
"""

from __future__ import annotations

from matplotlib.text import Annotation, Text

__all__ = ["place_line_labels", "label_boxes"]

#: Heights tried above a line's peak, in points.
_LEVELS = tuple(4 + 11 * k for k in range(8))
#: Gap kept between boxes, in pixels.
_PAD = 1.0


def place_line_labels(fig, labels) -> list:
    """Annotate ``labels`` = ``[(ax, frequency, amplitude, text), ...]`` (strongest
    first within each axes) without overlaps; returns the annotations drawn."""
    if not labels:
        return []
    fig.draw_without_rendering()  # settle the layout: screen positions are final
    renderer = fig.canvas.get_renderer()
    placed: dict[int, list] = {}
    drawn = []
    for ax, f, amp, text in labels:
        boxes = placed.setdefault(id(ax), [])
        for level in _LEVELS:
            ann = ax.annotate(
                text, (f, amp), xytext=(0, level), textcoords="offset points", ha="center",
                va="bottom", fontsize="x-small", annotation_clip=False,
                arrowprops=dict(arrowstyle="-", lw=0.4, color="0.5") if level > _LEVELS[0] else None,
            )
            ann.set_in_layout(False)
            box = _text_box(ann, renderer).padded(_PAD)
            if not any(box.overlaps(b) for b in boxes):
                boxes.append(box)
                drawn.append(ann)
                break
            ann.remove()
    return drawn


def _text_box(ann: Annotation, renderer):
    # the text alone: an annotation's own extent also spans its leader line
    return Text.get_window_extent(ann, renderer)


def label_boxes(ax, renderer=None) -> list:
    """Screen boxes of the texts of the line labels of ``ax``, for checking."""
    renderer = renderer or ax.figure.canvas.get_renderer()
    return [_text_box(a, renderer) for a in ax.texts if isinstance(a, Annotation)]
