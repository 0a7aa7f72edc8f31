"""Labels of spectral lines (``p f_L + q f_H``) that never overlap.

Combination lines crowd: at lambda = 1.2, ``f_H - f_L`` and ``f_L`` are 0.2 f_L apart.
Labels are placed after the figure's layout has settled (so their positions on screen
are final), strongest line first, each at the lowest of a few heights above its line
where its box meets no box placed before it and no other text of the figure (titles,
tick labels, legends), inside the figure; a label with no free height is left out
rather than drawn over another. Labels take no part in the layout, which so stays
where it settled.
"""

from __future__ import annotations

from matplotlib.text import Annotation, Text

from .text_check import figure_texts

__all__ = ["place_line_labels", "place_free", "label_boxes"]

#: Heights tried above a line's peak, in points.
_LEVELS = tuple(4 + 11 * k for k in range(8))
#: Gap kept between boxes, in pixels.
_PAD = 1.0


def place_line_labels(fig, labels) -> list:
    """Annotate ``labels`` = ``[(ax, frequency, amplitude, text), ...]`` (strongest
    first within each axes) without overlaps; returns the annotations drawn."""
    return place_free(fig, [(ax, (f, amp), text, [(0, level) for level in _LEVELS]) for ax, f, amp, text in labels])


def place_free(fig, candidates) -> list:
    """Annotate each of ``candidates`` = ``[(ax, xy, text, offsets), ...]`` at the
    first offset (points from ``xy``, in data coordinates) where its box meets no text
    of the figure (titles, tick labels, legends, labels placed before) and stays inside
    the figure; a candidate with no free offset is left out. Returns the annotations."""
    if not candidates:
        return []
    fig.draw_without_rendering()  # settle the layout: screen positions are final
    renderer = fig.canvas.get_renderer()
    boxes = [Text.get_window_extent(t, renderer).padded(_PAD) for t in figure_texts(fig)]
    drawn = []
    for ax, xy, text, offsets in candidates:
        for k, offset in enumerate(offsets):
            ann = ax.annotate(
                text, xy, xytext=offset, textcoords="offset points", ha="center",
                va="bottom", fontsize="x-small", annotation_clip=False,
                arrowprops=dict(arrowstyle="-", lw=0.4, color="0.5") if k else None,
            )
            ann.set_in_layout(False)
            box = _text_box(ann, renderer).padded(_PAD)
            inside = fig.bbox.x0 <= box.x0 and box.x1 <= fig.bbox.x1 and fig.bbox.y0 <= box.y0 and box.y1 <= fig.bbox.y1
            if inside and not any(box.overlaps(b) for b in boxes):
                boxes.append(box)
                drawn.append(ann)
                break
            ann.remove()
    return drawn


def _text_box(ann: Annotation, renderer):
    # the text alone (an annotation's own extent also spans its leader line), where
    # the annotation's offset puts it (positions are updated at draw time otherwise)
    ann.update_positions(renderer)
    return Text.get_window_extent(ann, renderer)


def label_boxes(ax, renderer=None) -> list:
    """Screen boxes of the texts of the line labels of ``ax``, for checking."""
    renderer = renderer or ax.figure.canvas.get_renderer()
    return [_text_box(a, renderer) for a in ax.texts if isinstance(a, Annotation)]
