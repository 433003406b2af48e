"""What the figures drawn from Python share with the command line's: numbers written by
the rule of ``auxlayer_plot::number`` (six significant digits, plain from 1e-3 to 1e4,
else a power of ten such as ``3×10⁻⁵``), log axes whose ticks follow it, and the states
panel of ``states.png``."""

import math
from typing import Any

SIGNIFICANT = 6
_SUP = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def _trim(s: str) -> str:
    if "." in s:
        s = s.rstrip("0").rstrip(".")
    return "0" if s == "-0" else s


def number(v: float) -> str:
    """``v`` as the command line writes a number for a reader: ``0.005``, ``1``,
    ``7.33861``, ``10⁻⁴``, ``2×10⁴``."""
    v = float(v)
    if math.isnan(v):
        return "NaN"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    if v == 0:
        return "0"
    e = math.floor(math.log10(abs(v)))
    scale = 10.0 ** (SIGNIFICANT - 1)
    mant = round(v / 10.0**e * scale) / scale
    if abs(mant) >= 10:
        mant /= 10
        e += 1
    elif abs(mant) < 1:
        mant *= 10
        e -= 1
    a = abs(mant) * 10.0**e
    if 1e-3 <= a < 1e4:
        return _trim(f"{v:.{max(SIGNIFICANT - 1 - e, 0)}f}")
    m = _trim(f"{mant:.{SIGNIFICANT - 1}f}")
    exp = str(e).translate(_SUP)
    if m in ("1", "-1"):
        return f"{m[:-1]}10{exp}"
    return f"{m}×10{exp}"


def log_ticks(ax: Any, which: str = "y") -> None:
    """Writes the ticks of ``ax``'s logarithmic ``which`` axis (``"x"`` or ``"y"``) by
    :func:`number`, as every log axis of the command line's figures: ``0.005``, ``1``,
    ``10⁻⁴``, never ``10⁰`` or ``2×10⁰``. Matplotlib keeps choosing which ticks it labels."""
    from matplotlib.ticker import LogFormatterSciNotation

    class _ByNumber(LogFormatterSciNotation):
        def __call__(self, x: float, pos: Any = None) -> str:
            return number(x) if super().__call__(x, pos) else ""

    axis = ax.yaxis if which == "y" else ax.xaxis
    axis.set_major_formatter(_ByNumber())
    axis.set_minor_formatter(_ByNumber(labelOnlyBase=False))
