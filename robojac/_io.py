"""Small shared helpers: numbers written as expressions of pi, JSON of numpy values,
readable tables, and atomic file writes. Used by the CLI and by every writer of files."""

from __future__ import annotations

import ast
import errno
import json
import math
import operator
import os
import tempfile
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from robojac.exceptions import InvalidArgument

_BINARY = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: lambda a, b: math.pow(a, b),  # float power: 9**9**9 overflows at once
}
_UNARY = {ast.UAdd: operator.pos, ast.USub: operator.neg}
_NAMES = {"pi": math.pi, "tau": math.tau, "e": math.e, "inf": math.inf}
_FUNCS = {"sqrt": math.sqrt, "deg": math.radians, "radians": math.radians}


def parse_number(text: str) -> float:
    """Evaluate a simple arithmetic expression such as ``pi/3``, ``-pi/2``, ``2*pi/3``, ``1e-3``.

    Only numbers, ``pi``, ``tau``, ``e``, ``+ - * / **``, parentheses and ``sqrt(...)`` /
    ``deg(...)`` are allowed; anything else raises :class:`InvalidArgument`.
    """
    source = text.strip()
    if not source:
        raise InvalidArgument("empty number")
    try:
        tree = ast.parse(source, mode="eval")
    except SyntaxError:
        raise InvalidArgument(f"not a number or expression of pi: {text!r}") from None

    def ev(node: ast.AST) -> float:
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if (
            isinstance(node, ast.Constant)
            and isinstance(node.value, (int, float))
            and not isinstance(node.value, bool)
        ):
            return float(node.value)
        if isinstance(node, ast.Name) and node.id.lower() in _NAMES:
            return _NAMES[node.id.lower()]
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            return _BINARY[type(node.op)](ev(node.left), ev(node.right))
        if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
            return _UNARY[type(node.op)](ev(node.operand))
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Name)
            and node.func.id in _FUNCS
            and len(node.args) == 1
            and not node.keywords
        ):
            return _FUNCS[node.func.id](ev(node.args[0]))
        raise InvalidArgument(f"not a number or expression of pi: {text!r}")

    try:
        value = float(ev(tree))
    except ZeroDivisionError:
        raise InvalidArgument(f"division by zero in {text!r}") from None
    except (OverflowError, ValueError) as exc:  # 10**400, sqrt(-1)
        raise InvalidArgument(f"cannot evaluate {text!r}: {exc}") from None
    return value


def parse_vector(text: str, *, length: int | None = None, what: str = "vector") -> np.ndarray:
    """Parse ``"0.5, 3.0, pi/3"`` into a float array, checking the length when given."""
    parts = [p for p in text.replace(";", ",").split(",")]
    if any(not p.strip() for p in parts):
        raise InvalidArgument(f"{what}: empty entry in {text!r}")
    values = np.array([parse_number(p) for p in parts], dtype=float)
    if length is not None and values.size != length:
        raise InvalidArgument(f"{what}: expected {length} numbers, got {values.size} in {text!r}")
    return values


def parse_joint_values(text: str) -> list[float] | dict[str, float]:
    """Parse joint positions: ``"0, pi/2, 0"`` (positional) or ``"j1=0.1, j3=pi"`` (by name).

    Returns a list for positional values and a dict for ``name=value`` pairs (mixing is an
    error).
    """
    parts = [p.strip() for p in text.split(",")]
    if not text.strip() or any(not p for p in parts):
        raise InvalidArgument(f"joint positions: empty entry in {text!r}")
    named = ["=" in p for p in parts]
    if all(named):
        out: dict[str, float] = {}
        for p in parts:
            name, _, value = p.partition("=")
            name = name.strip()
            if name in out:
                raise InvalidArgument(f"joint positions: {name!r} given twice")
            out[name] = parse_number(value)
        return out
    if any(named):
        raise InvalidArgument(
            f"joint positions: mix of positional values and name=value pairs in {text!r}"
        )
    return [parse_number(p) for p in parts]


def to_jsonable(value: Any) -> Any:
    """Convert numpy arrays/scalars, tuples, dataclasses with ``to_dict`` and paths to JSON.

    Non-finite floats (an infinite condition number at a singularity, a missing value)
    become ``null``: strict JSON has no ``Infinity`` or ``NaN``.
    """
    if hasattr(value, "to_dict") and callable(value.to_dict):
        return to_jsonable(value.to_dict())
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, (np.bool_,)):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, (float, np.floating)):
        f = float(value)
        if math.isnan(f) or math.isinf(f):
            return None  # JSON has no inf/nan: e.g. the condition number at a singularity
        return f
    if isinstance(value, Path):
        return str(value)
    return value


def dumps_json(value: Any) -> str:
    """JSON text of ``value`` (numpy-aware, non-finite floats made JSON-safe)."""
    return json.dumps(to_jsonable(value), indent=2)


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` atomically: a temporary file in the same folder, then rename.

    A reader never sees a half-written file and a failure leaves the old file untouched.
    """
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Binary variant of :func:`atomic_write_text`."""
    target = Path(path)
    if target.is_dir():
        raise IsADirectoryError(21, "is a folder, not a file", str(target))
    if not target.name:
        raise IsADirectoryError(21, "no file name given", str(target))
    if target.exists() and not target.is_file():  # never replace a device or a pipe
        raise OSError(errno.EINVAL, "not a regular file; refusing to replace it", str(target))
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    except OSError as exc:  # name the file the user asked for, not the temporary one
        raise type(exc)(exc.errno, exc.strerror, str(target)) from None
    try:
        # mkstemp makes the file 0600; give it the mode an ordinary write would (or keep the
        # mode of the file it replaces)
        try:
            mode = target.stat().st_mode & 0o7777
        except FileNotFoundError:
            umask = os.umask(0)
            os.umask(umask)
            mode = 0o666 & ~umask
        os.chmod(tmp, mode)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if isinstance(exc, OSError) and exc.errno is not None:
            raise type(exc)(exc.errno, exc.strerror, str(target)) from None
        raise


ZERO_RTOL = 1e-12
"""A value whose magnitude is at most this fraction of the scale it is compared with is zero to
rounding (double precision carries 16 digits; sums of products lose a few) [-]."""


def zero_to_rounding(x: float, scale: float | None, rtol: float = ZERO_RTOL) -> float:
    """``x``, or 0.0 when ``|x| <= rtol * |scale|``: zero to rounding relative to ``scale``.

    Human output only: ``cos(pi/2) = 6.1e-17`` next to entries of size 1, a singular value of
    7.6e-19 next to a largest one of 1.8. ``--json`` keeps the raw numbers. ``scale`` None (or
    not finite) leaves ``x`` alone.
    """
    x = float(x)
    if scale is None or not math.isfinite(x):
        return x
    s = abs(float(scale))
    return 0.0 if math.isfinite(s) and abs(x) <= rtol * s else x


def infinite_to_rounding(x: float, scale: float = 1.0, rtol: float = ZERO_RTOL) -> float:
    """``x``, or inf when ``scale / x`` is zero to rounding: a condition number
    ``sigma_max / sigma_min`` above ``1 / rtol`` comes from a sigma_min that is 0 to rounding."""
    x = float(x)
    return math.inf if math.isfinite(x) and abs(x) * rtol >= abs(scale) > 0 else x


def format_number(x: float, digits: int = 4, *, scale: float | None = None) -> str:
    """A number for tables: fixed point, ``-0`` shown as ``0``, huge/tiny in scientific.

    With ``scale``, a value that is zero to rounding relative to it (:func:`zero_to_rounding`)
    is shown as 0.
    """
    if x is None:
        return "-"
    x = zero_to_rounding(x, scale)
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    if x != 0 and (abs(x) >= 1e6 or abs(x) < 10 ** (-digits)):
        return f"{x:.{max(digits - 1, 1)}e}"
    s = f"{x:.{digits}f}"
    if float(s) == 0:
        s = f"{0:.{digits}f}"
    return s


def format_vector(values: Iterable[float], digits: int = 4, *, scale: float | None = None) -> str:
    """Joint positions (or any vector) as ``(0.1000, 0, -1.571)``-style text: each entry by
    :func:`format_number` (``-0`` as ``0``, huge/tiny in scientific, zero to rounding relative
    to ``scale`` as 0), in parentheses."""
    return "(" + ", ".join(format_number(v, digits, scale=scale) for v in values) + ")"


def largest_magnitude(values: Iterable[float]) -> float:
    """The largest finite ``|value|`` (0.0 if none): the scale of a table or a vector."""
    finite = [abs(float(v)) for v in values if v is not None and math.isfinite(float(v))]
    return max(finite, default=0.0)


def format_table(
    rows: Iterable[Sequence[Any]],
    header: Sequence[str] | None = None,
    *,
    digits: int = 4,
    scales: float | Sequence[float | None] | None = None,
) -> str:
    """Plain-text table with aligned columns; numbers right-aligned, text left-aligned.

    ``scales``: one scale for every number, or one per column (None: that column has none);
    a number that is zero to rounding relative to its scale is shown as 0.
    """
    cells: list[list[str]] = []
    numeric: list[list[bool]] = []
    for row in rows:
        out = []
        for i, v in enumerate(row):
            if _is_number(v):
                if scales is None or isinstance(scales, (int, float)):
                    scale = scales
                else:
                    scale = scales[i] if i < len(scales) else None
                out.append(format_number(v, digits, scale=scale))
            else:
                out.append(str(v))
        cells.append(out)
        numeric.append([_is_number(v) for v in row])
    all_rows = ([list(header)] if header else []) + cells
    if not all_rows:
        return ""
    ncol = max(len(r) for r in all_rows)
    widths = [max((len(r[i]) for r in all_rows if i < len(r)), default=0) for i in range(ncol)]
    lines = []
    if header:
        lines.append("  ".join(h.ljust(widths[i]) for i, h in enumerate(header)).rstrip())
        lines.append("  ".join("-" * w for w in widths))
    for r, isnum in zip(cells, numeric):
        lines.append(
            "  ".join(
                (c.rjust(widths[i]) if isnum[i] else c.ljust(widths[i])) for i, c in enumerate(r)
            ).rstrip()
        )
    return "\n".join(lines)


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)
