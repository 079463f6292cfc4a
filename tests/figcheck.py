"""Shared readability checks for every figure geardyn writes (used by tests/test_figures.py).

A figure is drawn with the Agg canvas and its text is measured in display pixels
(``Text.get_window_extent``).  Three facts are checked:

* no two visible, non-empty texts overlap (tick labels, axis labels, titles,
  annotations, legend entries, colour-bar labels);
* no text is clipped by the figure edge;
* no legend that sits inside its axes covers a plotted curve (every visible
  ``Line2D`` of those axes is sampled densely in display coordinates).

The overlap test uses each text's own rectangle (turned with the text when it is
rotated) shrunk by ``pad`` pixels on each side, so that boxes which merely touch
(a glyph's ascender box meeting the next line's) do not count.
"""
from __future__ import annotations

import itertools

import numpy as np


def _tick_labels(ax):
    """Tick labels that are drawn: visible, non-empty, with their tick inside the view interval."""
    out = []
    for axis in (ax.xaxis, ax.yaxis):
        lo, hi = sorted(axis.get_view_interval())
        span = hi - lo
        for tick in axis.get_major_ticks() + axis.get_minor_ticks():
            loc = tick.get_loc()
            if loc is None or not (lo - 1e-9 * span <= loc <= hi + 1e-9 * span):
                continue
            for lab in (tick.label1, tick.label2):
                if lab.get_visible() and lab.get_text().strip():
                    out.append(lab)
    return out


def drawn_texts(fig) -> list:
    """Every text a reader sees: (description, Text) with its window extent valid after a draw."""
    from matplotlib.legend import Legend
    from matplotlib.text import Text

    fig.canvas.draw()
    skip = set()
    for leg in fig.findobj(Legend):  # texts of a hidden legend are not drawn
        if not leg.get_visible():
            skip.update(id(t) for t in leg.findobj(Text))
    texts = []
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        for lab in _tick_labels(ax):
            skip.add(id(lab))
            texts.append((f"tick label {lab.get_text()!r}", lab))
        for axis in (ax.xaxis, ax.yaxis):
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                skip.add(id(tick.label1))
                skip.add(id(tick.label2))
    for t in fig.findobj(Text):
        if id(t) in skip or not t.get_text().strip() or not t.get_visible():
            continue
        ax = t.axes
        if ax is not None and not ax.get_visible():
            continue
        texts.append((f"text {t.get_text()!r}", t))
    return texts


def _boxes(fig):
    r = fig.canvas.get_renderer()
    out = []
    for desc, t in drawn_texts(fig):
        bb = t.get_window_extent(r)
        if bb.width > 0 and bb.height > 0:
            out.append((desc, bb, t))
    return out


def _rectangle(t, bb, renderer, pad):
    """Corners (4, 2) of the text's own (rotated) rectangle, shrunk by pad px per side.

    The axis-aligned window extent of a rotated text is larger than the text; its own
    rectangle is the unrotated size (measured with rotation 0) turned by the rotation
    about the extent's centre, which is also the rectangle's centre.
    """
    ang = np.deg2rad(t.get_rotation())
    if abs(np.sin(ang)) < 1e-9:
        w, h = bb.width, bb.height
    else:
        rot = t.get_rotation()
        t.set_rotation(0)
        b0 = t.get_window_extent(renderer)
        t.set_rotation(rot)
        w, h = b0.width, b0.height
    w, h = max(w - 2 * pad, 0.0), max(h - 2 * pad, 0.0)
    c = np.array([0.5 * (bb.x0 + bb.x1), 0.5 * (bb.y0 + bb.y1)])
    R = np.array([[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]])
    corners = np.array([[-w, -h], [w, -h], [w, h], [-w, h]]) / 2
    return c + corners @ R.T


def _separated(P, Q) -> bool:
    """Separating-axis test for two convex quadrilaterals."""
    for poly in (P, Q):
        for i in range(4):
            e = poly[(i + 1) % 4] - poly[i]
            n = np.array([-e[1], e[0]])
            if not n.any():
                continue
            a, b = P @ n, Q @ n
            if a.max() <= b.min() or b.max() <= a.min():
                return True
    return False


def text_overlaps(fig, pad: float = 1.0) -> list[str]:
    """Pairs of drawn texts whose own rectangles (rotated texts included, shrunk by ``pad`` px per side) intersect."""
    r = fig.canvas.get_renderer()
    boxes = _boxes(fig)
    rects = [_rectangle(t, bb, r, pad) for _, bb, t in boxes]
    bad = []
    for (i, (da, a, _)), (j, (db, b, _)) in itertools.combinations(enumerate(boxes), 2):
        w = min(a.x1, b.x1) - max(a.x0, b.x0)
        h = min(a.y1, b.y1) - max(a.y0, b.y0)
        if w > 0 and h > 0 and not _separated(rects[i], rects[j]):
            bad.append(f"{da} overlaps {db}")
    return bad


def clipped_texts(fig, pad: float = 0.5) -> list[str]:
    """Texts that reach outside the figure canvas."""
    W, H = fig.canvas.get_width_height()
    return [f"{d} clipped at the figure edge ({bb.x0:.0f},{bb.y0:.0f})-({bb.x1:.0f},{bb.y1:.0f}) in {W}x{H}"
            for d, bb, _ in _boxes(fig) if bb.x0 < -pad or bb.y0 < -pad or bb.x1 > W + pad or bb.y1 > H + pad]


def legends_covering_data(fig, samples: int = 400) -> list[str]:
    """Legends placed inside their axes whose box contains a point of one of that axes' curves."""
    from matplotlib.legend import Legend
    from matplotlib.lines import Line2D

    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    bad = []
    for ax in fig.axes:
        legs = [c for c in ax.get_children() if isinstance(c, Legend) and c.get_visible()]
        if not legs:
            continue
        axes_group = [a for a in fig.axes if a.bbox.bounds == ax.bbox.bounds]  # twins share the box
        box = ax.get_window_extent(r)
        for leg in legs:
            lb = leg.get_window_extent(r)
            inside = lb.x0 < box.x1 and lb.x1 > box.x0 and lb.y0 < box.y1 and lb.y1 > box.y0
            if not inside:
                continue
            for a in axes_group:
                for ln in a.get_lines():
                    if not isinstance(ln, Line2D) or not ln.get_visible():
                        continue
                    xy = np.column_stack([ln.get_xdata(orig=False), ln.get_ydata(orig=False)]).astype(float)
                    if len(xy) == 0:
                        continue
                    pts = ln.get_transform().transform(xy)
                    if ln.get_linestyle() not in ("None", "none", "", " ") and len(pts) > 1:
                        s = np.linspace(0, 1, samples)
                        seg = np.concatenate([pts[i] + s[:, None] * (pts[i + 1] - pts[i]) for i in range(len(pts) - 1)])
                        pts = np.vstack([pts, seg])
                    pts = pts[np.all(np.isfinite(pts), axis=1)]
                    # only what is drawn inside the axes counts
                    vis = (pts[:, 0] >= box.x0) & (pts[:, 0] <= box.x1) & (pts[:, 1] >= box.y0) & (pts[:, 1] <= box.y1)
                    hit = vis & (pts[:, 0] > lb.x0) & (pts[:, 0] < lb.x1) & (pts[:, 1] > lb.y0) & (pts[:, 1] < lb.y1)
                    if hit.any():
                        bad.append(f"legend of {ax.get_title()!r} covers curve {ln.get_label()!r}")
    return bad


def readability_problems(fig) -> list[str]:
    """All of the above for one figure; an empty list means readable."""
    return text_overlaps(fig) + clipped_texts(fig) + legends_covering_data(fig)


def assert_readable(fig, name: str = "figure") -> None:
    """Fail with every readability problem of ``fig`` listed."""
    probs = readability_problems(fig)
    assert not probs, f"{name}: " + "; ".join(probs)
