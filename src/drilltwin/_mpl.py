"""Matplotlib for every figure of the package: the Agg backend, plain tick labels (no offset,
no ×10ⁿ factor in a corner, plain numbers on a log axis) and a smallest span of each linear
axis, so that a flat signal's round-off (a stable run's 1e-9 rpm) is not magnified into a
panel-filling wiggle.

The smallest span is set by the display unit in the axis label's brackets ("WOB [kN]":
MIN_SPAN["kN"]) and is at least RELATIVE_SPAN × the axis centre; an axis that starts at or
above zero is not widened below zero. `save` applies both to every axis of a figure, writes
it and closes it; every plotting module saves through it.
"""

from __future__ import annotations

import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.ticker import LogFormatter, ScalarFormatter  # noqa: E402

MIN_SPAN = {
    "rpm": 2.0, "kN": 1.0, "kN·m": 0.5, "N·m": 1.0, "m/h": 1.0, "mm/rev": 0.2, "mm/s": 0.05, "MPa": 1.0,
    "bar": 1.0, "sg": 0.02, "m": 0.1, "m MD": 0.1, "mm": 0.1, "L/min": 5.0, "m³": 0.05, "kg/m³": 1.0,
}
"""Smallest span of a linear axis [display unit], by the unit in its label's brackets: far
above round-off, below any span a lab-scale signal (a 3 kN drill-off) really has."""
RELATIVE_SPAN = 1e-3
"""Smallest span of any linear axis as a fraction of |axis centre| [-]."""
_UNIT = re.compile(r"\[([^\]]+)\]")


def spanned(lo: float, hi: float, span: float) -> tuple[float, float]:
    """(lo, hi) widened about its middle to at least span; kept if already wider."""
    if hi - lo >= span:
        return lo, hi
    mid = 0.5 * (lo + hi)
    return mid - 0.5 * span, mid + 0.5 * span


def _floor_span(axis, get_lim, set_lim) -> None:
    if axis.get_scale() != "linear":
        return
    a, b = get_lim()
    lo, hi = min(a, b), max(a, b)
    unit = _UNIT.search(axis.get_label_text())
    span = max(MIN_SPAN.get(unit.group(1).strip(), 0.0) if unit else 0.0, RELATIVE_SPAN * abs(0.5 * (lo + hi)))
    new_lo, new_hi = spanned(lo, hi, span)
    if lo >= 0 > new_lo:                                  # a non-negative axis is not widened below 0
        new_lo, new_hi = 0.0, new_hi - new_lo
    if (new_lo, new_hi) != (lo, hi):
        set_lim((new_lo, new_hi) if a <= b else (new_hi, new_lo))


def finish(fig: Figure) -> Figure:
    """Plain tick labels and the smallest spans (module docstring) on every axis of fig."""
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            formatter = axis.get_major_formatter()
            if isinstance(formatter, ScalarFormatter):
                formatter.set_useOffset(False)
                formatter.set_scientific(False)
            elif axis.get_scale() == "log":                   # 40, 100, 200 rather than 4×10¹, 10², 2×10²
                axis.set_major_formatter(LogFormatter(labelOnlyBase=False, minor_thresholds=(1, 0.4)))
                axis.set_minor_formatter(LogFormatter(labelOnlyBase=False, minor_thresholds=(1, 0.4)))
        _floor_span(ax.xaxis, ax.get_xlim, ax.set_xlim)
        _floor_span(ax.yaxis, ax.get_ylim, ax.set_ylim)
    return fig


def save(fig: Figure, path: Path, dpi: int = 110, tight: bool = True) -> Path:
    """finish(fig), lay it out tightly (unless tight is False: the figure places its axes
    itself), write it to path (PNG; the folder is made) and close it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    finish(fig)
    if tight:
        fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
