"""Published reference tables (CSV in ``models/tables``) as smooth CasADi expressions.

A table file is plain CSV: comment lines start with ``#`` and must include at
least one ``# source:`` line (the citation); then a header row naming the
columns; then numbers. The first column is the abscissa and must increase
strictly.

Tables become SX expressions that CasADi can generate as plain C: a monotone
piecewise-cubic Hermite interpolant (PCHIP, Fritsch & Carlson 1980, with the
slopes of Fritsch & Butland 1984 as SciPy's ``PchipInterpolator`` computes
them) written with ``if_else``. It is C1, never overshoots the data, and its
derivatives are usable by AD. Outside the tabulated range the end values are
held (documented per table where it is used).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from soccer_casadi.model.params import ParameterError


@dataclass(frozen=True)
class Table:
    """A loaded reference table.

    Attributes
    ----------
    path : pathlib.Path
        File it came from.
    columns : tuple of str
        Column names from the header row.
    data : numpy.ndarray
        (rows, columns) values.
    source : str
        The citation (the ``# source:`` comment lines joined).
    """

    path: Path
    columns: tuple[str, ...]
    data: np.ndarray
    source: str

    def column(self, name: str) -> np.ndarray:
        """The values of column ``name``."""
        if name not in self.columns:
            raise ParameterError(f"{self.path}: no column {name!r}; it has {', '.join(self.columns)}")
        return self.data[:, self.columns.index(name)]


def resolve_table_path(name: str | Path) -> Path:
    """A table path as given, or a bare name looked up in ``models/tables`` (``.csv`` optional)."""
    from soccer_casadi.model.config import models_dir

    path = Path(name)
    if path.is_file():
        return path
    candidate = models_dir() / "tables" / (path.name if path.suffix else f"{path.name}.csv")
    if candidate.is_file():
        return candidate
    choices = ", ".join(sorted(p.stem for p in (models_dir() / "tables").glob("*.csv"))) or "none"
    raise ParameterError(f"no such table file: {name}; give a CSV path or one of: {choices}")


#: Table columns that cannot be negative, and why (drag and lift tables).
NONNEGATIVE_COLUMNS = {
    "s": "the spin parameter S = r |w| / |v| is a ratio of magnitudes",
    "cl": "C_L is the size of the Magnus lift, its direction comes from w x v "
          "(a negative C_L, lift against w x v, is not part of this model)",
    "reynolds": "the Reynolds number is a ratio of magnitudes",
    "cd": "a negative drag coefficient would push the ball forwards, energy from nowhere",
}


def load_table(name: str | Path, columns: tuple[str, ...]) -> Table:
    """Load and validate a CSV table.

    Parameters
    ----------
    name : str or Path
        File path, or a name in ``models/tables``.
    columns : tuple of str
        The column names the table must have, abscissa first, in this order.

    Returns
    -------
    Table

    Raises
    ------
    ParameterError
        Missing citation, wrong header, non-numeric or non-finite values, fewer
        than two rows, or abscissae that do not increase strictly.
    """
    path = resolve_table_path(name)
    source_lines: list[str] = []
    rows: list[list[str]] = []
    with path.open(newline="") as handle:
        for line in handle:
            stripped = line.strip()
            if not stripped:
                continue
            if stripped.startswith("#"):
                text = stripped.lstrip("#").strip()
                if text.lower().startswith("source:"):
                    source_lines.append(text[len("source:"):].strip())
                continue
            rows.append(next(csv.reader([stripped])))
    if not source_lines:
        raise ParameterError(f"{path}: a table needs a '# source: <citation>' comment line")
    if not rows or tuple(c.strip() for c in rows[0]) != columns:
        raise ParameterError(f"{path}: the header row must be {','.join(columns)}")
    values = []
    for number, row in enumerate(rows[1:], start=2):
        if len(row) != len(columns):
            raise ParameterError(f"{path}: data row {number} has {len(row)} values, expected {len(columns)}")
        try:
            parsed = [float(v) for v in row]
        except ValueError:
            raise ParameterError(f"{path}: data row {number} is not all numbers: {','.join(row)}") from None
        if not all(math.isfinite(v) for v in parsed):
            raise ParameterError(f"{path}: data row {number} has a non-finite value")
        values.append(parsed)
    data = np.array(values, dtype=float).reshape(-1, len(columns))
    if data.shape[0] < 2:
        raise ParameterError(f"{path}: a table needs at least two data rows")
    if np.any(np.diff(data[:, 0]) <= 0):
        raise ParameterError(f"{path}: the {columns[0]} column must increase strictly from row to row")
    for index, column in enumerate(columns):
        reason = NONNEGATIVE_COLUMNS.get(column)
        if reason and np.any(data[:, index] < 0):
            row = int(np.argmax(data[:, index] < 0)) + 2
            raise ParameterError(f"{path}: data row {row} has {column} = {data[row - 2, index]:g} < 0; {reason}")
    return Table(path, columns, data, " ".join(source_lines))


def pchip_slopes(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Node slopes of the monotone cubic Hermite interpolant (as SciPy's PchipInterpolator).

    Parameters
    ----------
    x : numpy.ndarray
        Strictly increasing abscissae.
    y : numpy.ndarray
        Ordinates.

    Returns
    -------
    numpy.ndarray
        dy/dx at each node.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    h = np.diff(x)
    m = np.diff(y) / h
    if len(x) == 2:
        return np.array([m[0], m[0]])
    d = np.zeros_like(x)
    for k in range(1, len(x) - 1):
        if m[k - 1] * m[k] <= 0.0:
            d[k] = 0.0
        else:
            w1 = 2.0 * h[k] + h[k - 1]
            w2 = h[k] + 2.0 * h[k - 1]
            d[k] = (w1 + w2) / (w1 / m[k - 1] + w2 / m[k])
    d[0] = _pchip_end_slope(h[0], h[1], m[0], m[1])
    d[-1] = _pchip_end_slope(h[-1], h[-2], m[-1], m[-2])
    return d


def _pchip_end_slope(h0: float, h1: float, m0: float, m1: float) -> float:
    d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    if np.sign(d) != np.sign(m0):
        return 0.0
    if np.sign(m0) != np.sign(m1) and abs(d) > abs(3.0 * m0):
        return 3.0 * m0
    return d


def cubic_coefficients(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Per-segment coefficients c0..c3 of y = sum c_j (s - x_i)^j, shape (segments, 4)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    d = pchip_slopes(x, y)
    h = np.diff(x)
    m = np.diff(y) / h
    c2 = (3.0 * m - 2.0 * d[:-1] - d[1:]) / h
    c3 = (d[:-1] + d[1:] - 2.0 * m) / h**2
    return np.column_stack([y[:-1], d[:-1], c2, c3])


def _segments(s: ca.SX, x: np.ndarray, pieces: list[ca.SX], below: ca.SX, above: ca.SX) -> ca.SX:
    result = above
    result = ca.if_else(s <= x[-1], pieces[-1], result)
    for i in range(len(pieces) - 2, -1, -1):
        result = ca.if_else(s < x[i + 1], pieces[i], result)
    return ca.if_else(s < x[0], below, result)


def pchip_expression(s: ca.SX, x: np.ndarray, y: np.ndarray) -> ca.SX:
    """The PCHIP interpolant of (x, y) at the symbol ``s``, end values held outside.

    Parameters
    ----------
    s : casadi.SX
        Scalar where to evaluate.
    x, y : numpy.ndarray
        Table abscissae (strictly increasing) and ordinates.

    Returns
    -------
    casadi.SX
    """
    coeffs = cubic_coefficients(x, y)
    pieces = []
    for i, (c0, c1, c2, c3) in enumerate(coeffs):
        ds = s - x[i]
        pieces.append(c0 + ds * (c1 + ds * (c2 + ds * c3)))
    return _segments(s, x, pieces, ca.SX(float(y[0])), ca.SX(float(y[-1])))


def require_origin(x: np.ndarray, y: np.ndarray) -> None:
    """Refuse a table for :func:`pchip_ratio_expression` that does not start at (0, 0).

    Raises
    ------
    ParameterError
        ``x[0]`` or ``y[0]`` is not zero.
    """
    if x[0] != 0.0 or y[0] != 0.0:
        raise ParameterError("a table used as y/x must start with the row 0,0 (no spin, no lift)")


def pchip_ratio_expression(s: ca.SX, x: np.ndarray, y: np.ndarray) -> ca.SX:
    """The PCHIP interpolant of (x, y) divided by ``s``, smooth down to s = 0.

    The table must start at (0, 0): its first cubic then has no constant term
    and dividing by s leaves a polynomial. Used for C_L(S)/S in the Magnus force.

    Parameters
    ----------
    s : casadi.SX
        Scalar >= 0.
    x, y : numpy.ndarray
        Table with x[0] = y[0] = 0.

    Returns
    -------
    casadi.SX
    """
    require_origin(x, y)
    coeffs = cubic_coefficients(x, y)
    _, c1, c2, c3 = coeffs[0]
    pieces = [c1 + s * (c2 + s * c3)]
    for i, (c0, d1, d2, d3) in enumerate(coeffs[1:], start=1):
        ds = s - x[i]
        pieces.append((c0 + ds * (d1 + ds * (d2 + ds * d3))) / s)
    return _segments(s, x, pieces, ca.SX(float(c1)), float(y[-1]) / s)
