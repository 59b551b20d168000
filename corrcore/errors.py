"""Errors a user can act on, and the input checks that raise them.

Every message names the parameter, its value and the valid range (or, for a refused amount of
work, the estimate and the limit). The limits themselves are listed in docs/limits.md.
"""

from __future__ import annotations

import json
import math
import numbers
import os
import stat

MAX_INPUT_FILE_BYTES = 1 << 20
"""Largest parameter or geometry file read, bytes (1 MiB; the paper wheelset's JSON is < 2 kB)."""


class InputError(ValueError):
    """Bad user input. The message names the parameter, its value and what is allowed."""


def short(value, width: int = 60) -> str:
    """``repr(value)`` cut to ``width`` characters, so a message stays one readable line."""
    text = repr(value)
    return text if len(text) <= width else text[:width - 3] + "..."


def _as_float(name: str, value) -> float:
    """``float(value)`` for a real number; booleans, strings and None are not numbers."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        if not (hasattr(value, "dtype") and getattr(value, "shape", None) == ()
                and value.dtype.kind in "iuf"):   # 0-d numpy arrays of numbers are numbers
            raise InputError(f"{name} = {short(value)} is not a number")
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{name} = {short(value)} is not a number") from None


def check_range(name: str, value: float, low: float | None = None, high: float | None = None,
                *, low_open: bool = False, high_open: bool = False, unit: str = "") -> float:
    """Return ``float(value)`` or raise :class:`InputError` if it is not a finite number in the range.

    ``low_open``/``high_open`` make the bound strict. ``unit`` is only used in the message.
    Booleans, strings and None are refused (``True`` is not 1 and ``"no"`` is not a number).
    """
    v = _as_float(name, value)
    u = f" {unit}" if unit else ""
    lo_txt = "-inf" if low is None else f"{low:g}"
    hi_txt = "inf" if high is None else f"{high:g}"
    rng = f"{'(' if low_open or low is None else '['}{lo_txt}, {hi_txt}{')' if high_open or high is None else ']'}"
    bad = not math.isfinite(v)
    if low is not None:
        bad |= v <= low if low_open else v < low
    if high is not None:
        bad |= v >= high if high_open else v > high
    if bad:
        raise InputError(f"{name} = {v:g}{u} is outside the valid range {rng}{u}")
    return v


def check_integer(name: str, value, low: int, high: int) -> int:
    """Return ``int(value)`` for an integral number in [low, high]; InputError otherwise."""
    v = check_range(name, value, low, high)
    if not v.is_integer():
        raise InputError(f"{name} = {v:g} is not an integer")
    return int(v)


def check_work(parameter: str, quantity: str, estimate: float, limit: float, hint: str = "") -> None:
    """Refuse, before any allocation, work whose estimated size ``estimate`` exceeds ``limit``.

    ``quantity`` says what is counted (e.g. "FE elements"); the message names the parameter,
    the estimate and the limit, and points to docs/limits.md.
    """
    if estimate > limit:
        tail = f"; {hint}" if hint else ""
        raise InputError(f"{parameter}: {quantity} estimated at {estimate:,.0f} exceeds the limit of "
                         f"{limit:,.0f} (docs/limits.md){tail}")


def parse_json_text(text: str | bytes, what: str):
    """Parse JSON text from a user; InputError (naming ``what``) for anything that is not plain JSON.

    Refused: empty text, bytes that are not UTF-8, malformed JSON, nesting beyond the interpreter's
    recursion limit, integers of more than 4300 digits and the non-standard NaN / Infinity.
    """
    if isinstance(text, (bytes, bytearray)):
        try:
            text = bytes(text).decode("utf-8-sig")
        except UnicodeDecodeError as exc:
            raise InputError(f"{what} is not UTF-8 text (byte {exc.start}): save it as UTF-8 JSON") from None
    if not isinstance(text, str):
        raise InputError(f"{what} must be JSON text, got {type(text).__name__}")
    if not text.strip():
        raise InputError(f"{what} is empty: expected a JSON object")

    def no_constant(c):
        raise InputError(f"{what} holds {c}, which is not a number in JSON: give finite numbers")

    try:
        return json.loads(text, parse_constant=no_constant)
    except InputError:
        raise
    except RecursionError:
        raise InputError(f"{what} is nested too deeply to be a parameter file") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"{what} is not valid JSON: {exc}") from None
    except ValueError:   # an integer of more than 4300 digits (sys.get_int_max_str_digits)
        raise InputError(f"{what} holds a number of more than 4300 digits") from None


def read_json_file(path, what: str = "file", max_bytes: int = MAX_INPUT_FILE_BYTES):
    """Read and parse a JSON parameter file: a regular file of at most ``max_bytes`` bytes.

    Devices (/dev/zero), FIFOs, sockets and directories are refused without reading (the file is
    opened non-blocking and checked with fstat, so a FIFO cannot hang the reader).
    """
    name = f"{what} {short(str(path))}"
    try:
        fd = os.open(os.fspath(path), os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except FileNotFoundError:
        raise InputError(f"{name} does not exist") from None
    except IsADirectoryError:
        raise InputError(f"{name} is a directory, not a file") from None
    except OSError as exc:
        raise InputError(f"{name} cannot be opened: {exc.strerror}") from None
    try:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            raise InputError(f"{name} is a directory, not a file")
        if not stat.S_ISREG(st.st_mode):
            raise InputError(f"{name} is not a regular file (a device, FIFO or socket)")
        if st.st_size > max_bytes:
            raise InputError(f"{name} has {st.st_size:,} bytes, more than the limit of {max_bytes:,} "
                             "(docs/limits.md)")
        with os.fdopen(os.dup(fd), "rb") as fh:
            data = fh.read(max_bytes + 1)
    finally:
        os.close(fd)
    if len(data) > max_bytes:
        raise InputError(f"{name} has more than the limit of {max_bytes:,} bytes (docs/limits.md)")
    return parse_json_text(data, name)
