"""Locale-aware number cells: Kinovea writes numbers in the user's locale.

Kinovea formats CSV numbers with the decimal separator of the Windows locale
(or a preference override) and, when that separator is a comma, switches the
list separator to ``;``. A French or German export therefore reads
``"1,5";"2,25"``. Kinovea itself never writes digit grouping, but a file that
went through a spreadsheet may carry it (``1.234,5`` or ``1 234,5``), so
grouping is accepted where it is unambiguous: groups of exactly three digits
after a first group of one to three.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable

DECIMALS = (".", ",")

# Characters that may group thousands, per decimal mark. Spaces include the
# no-break and narrow no-break spaces that French locales use.
_GROUPS = {
    ".": (",", "'", " ", "\u00a0", "\u202f"),
    ",": (".", "'", " ", "\u00a0", "\u202f"),
}
_NONFINITE = re.compile(r"[+-]?(?:nan|inf|infinity|\u221e)", re.IGNORECASE)
_DIGITS = re.compile(r"\d+")
_EXPONENT = re.compile(r"[eE][+-]?\d+")


def parse_number(text: str, decimal: str = ".") -> float:
    """Parse one numeric cell written with ``decimal`` as the decimal mark.

    Raises ValueError (message says what was expected) for anything that is
    not a finite number in that locale, so a typo is never read as zero.
    """
    if decimal not in DECIMALS:
        raise ValueError(f"decimal mark must be '.' or ',', got {decimal!r}")
    s = text.strip().replace("\u2212", "-")
    if _NONFINITE.fullmatch(s):
        raise ValueError(f"expected a finite number, got {text!r}")
    sign = ""
    if s and s[0] in "+-":
        sign, s = s[0], s[1:]
    exponent = ""
    match = re.search(r"[eE][+-]?\d+$", s)
    if match:
        exponent, s = match.group(0), s[: match.start()]
    if s.count(decimal) > 1:
        raise ValueError(f"expected a number with one {decimal!r} decimal mark, got {text!r}")
    whole, _, fraction = s.partition(decimal)
    if fraction and not _DIGITS.fullmatch(fraction):
        raise ValueError(f"expected a number, got {text!r}")
    if not whole and not fraction:
        raise ValueError(f"expected a number, got {text!r}")
    whole = _ungroup(whole, decimal, text)
    value = float(f"{sign}{whole or '0'}.{fraction or '0'}{exponent}")
    if not math.isfinite(value):
        raise ValueError(f"expected a finite number, got {text!r}")
    return value


def _ungroup(whole: str, decimal: str, text: str) -> str:
    """Digits of the integer part with any (valid) thousands grouping removed."""
    if not whole or _DIGITS.fullmatch(whole):
        return whole
    for group in _GROUPS[decimal]:
        if group in whole:
            parts = whole.split(group)
            if (
                1 <= len(parts[0]) <= 3
                and all(_DIGITS.fullmatch(p) for p in parts)
                and all(len(p) == 3 for p in parts[1:])
            ):
                return "".join(parts)
            break
    raise ValueError(f"expected a number, got {text!r}")


def _parses(cell: str, decimal: str) -> bool:
    try:
        parse_number(cell, decimal)
    except ValueError:
        return False
    return True


def guess_decimal(cells: Iterable[str], delimiter: str) -> str:
    """Decide the decimal mark of a whole file from its numeric-looking cells.

    Why per file and not per cell: ``1,234`` alone is either 1.234 or 1234;
    only the rest of the file can tell. Rules, in order:

    1. A cell holding both marks (``1.234,5``) settles it: the last one is decimal.
    2. A mark that fails to parse some cell is ruled out (``1,5`` rules out ``.``
       as decimal, since ``1,5`` is not valid grouping).
    3. If both still fit, a file where only one mark occurs uses that mark;
       otherwise follow the list separator (``;`` goes with the decimal comma,
       as Kinovea does).
    """
    sample = [c.strip() for c in cells if c.strip() and any(ch.isdigit() for ch in c)]
    for cell in sample:
        if "." in cell and "," in cell:
            return "," if cell.rfind(",") > cell.rfind(".") else "."
    fits = [d for d in DECIMALS if all(_parses(c, d) for c in sample)]
    if len(fits) == 1:
        return fits[0]
    has_comma = any("," in c for c in sample)
    has_point = any("." in c for c in sample)
    if has_comma and not has_point:
        return ","
    if has_point and not has_comma:
        return "."
    return "," if delimiter == ";" else "."
