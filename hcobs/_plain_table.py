"""The plain-table reader: comma-separated numbers parsed by numpy straight from bytes.

A *plain* table is one row per line, every line with the same number of fields, each
field a number or empty (NaN), bytes printable ASCII: what hcobs writes and what most
phone apps write once their dialect (delimiter, decimal comma) is mapped onto commas and
points. It is read a block of a few MB at a time, no Python string made per field:
:func:`plain_rows` gives the columns, or None when a row is not plain, for the caller's
own line-by-line reader (which names a bad line and column). Decimal fields are read by
a numpy fast path that gives Python's ``float`` bitwise (:func:`_decimal_fields`); other
numbers by :func:`load_text` (numpy's ``loadtxt``).

Used by the recording reader (:mod:`hcobs.recordings.recording`) and the phone apps'
text tables (:mod:`hcobs.phone.text`); it knows nothing of either (layer 1 of
``docs/architecture.md``).
"""

from __future__ import annotations

import io
import re

import numpy as np

__all__ = ["load_text", "plain_rows"]

#: Characters of rows parsed by numpy at once (a few MB of memory per block).
_BLOCK_CHARS = 1 << 21
#: Bytes a plain table's rows may hold: printable ASCII, tab and the line feed.
_PLAIN_BYTES = bytes([9, 10, *range(32, 127)])


def plain_rows(handle, n_fields: int, kept: list[int]) -> list[np.ndarray] | None:
    """The columns ``kept`` of the plain table in the rest of ``handle``, or None.

    ``handle`` is a binary file positioned after the header; every row must have
    ``n_fields`` comma-separated fields, and the columns at the indices ``kept`` are
    returned as float arrays (an empty field is NaN), in the order of ``kept``.

    None when any row is not plain (blank, commented, another number of fields, a
    field that is not a number, a byte outside printable ASCII and tab); the caller
    then reads line by line. A first pass counts the lines; the second parses a block
    of :data:`_BLOCK_CHARS` at a time into the columns.
    """
    start = handle.tell()
    n_max = 1 + sum(_line_feeds(chunk) for chunk in iter(lambda: handle.read(1 << 22), b""))
    handle.seek(start)
    columns = [np.empty(n_max) for _ in kept]
    n_rows = 0
    rest = b""
    while True:
        chunk = handle.read(_BLOCK_CHARS)
        buffer = rest + chunk
        cut = buffer.rfind(b"\n") + 1 if chunk else len(buffer)  # whole lines; all at the end
        block, rest = buffer[:cut], buffer[cut:]
        if chunk and not block:
            continue
        if not block:
            break
        if block.translate(None, _PLAIN_BYTES):
            return None
        block = block if block.endswith(b"\n") else block + b"\n"
        if block.startswith(b"\n") or b"\n\n" in block:  # a blank line: numpy would skip it
            return None
        parsed = _parse_block(block, n_fields, kept)
        if parsed is None:
            return None
        for column, values in zip(columns, parsed):
            column[n_rows : n_rows + values.size] = values
        n_rows += parsed[0].size
    return [column[:n_rows] for column in columns]


def _line_feeds(data: bytes) -> int:
    """The line feeds in ``data``: numpy's vectorised compare counts them about 4 times
    faster than ``bytes.count`` (5.6 MB: 1.5 against 5.7 ms, alternated runs)."""
    return int(np.count_nonzero(np.frombuffer(data, dtype=np.uint8) == ord("\n")))


def _parse_block(block: bytes, n_fields: int, kept: list[int]) -> list[np.ndarray] | None:
    """The columns ``kept`` of a block of plain lines as floats (empty fields NaN), or None.

    Decimal text is read by :func:`_decimal_columns`; a block it does not take (a field
    with other bytes than :data:`_NUMBER_BYTES`, e.g. ``nan`` or spaces, or a column of
    long numbers) by numpy's ``loadtxt`` (:func:`_parse_filled_block`).
    """
    columns = _decimal_columns(block, n_fields, kept)
    if columns is None:
        rows = _parse_filled_block(block)
        if rows is None or rows.shape != (block.count(b"\n"), n_fields):
            return None
        columns = [rows[:, j] for j in kept]
    return columns


#: Bytes of the fields :func:`_decimal_fields` leaves to ``float``: within them Python's
#: ``float`` and numpy's ``loadtxt`` accept the same numbers and give the same values.
_NUMBER_BYTES = b"0123456789+-.eE"


def _decimal_columns(block: bytes, n_fields: int, kept: list[int]) -> list[np.ndarray] | None:
    """The columns ``kept`` of a block of comma-separated decimal lines (empty = NaN), or None.

    The fields are located once (every comma and line feed); each column's filled
    fields are then read together by :func:`_decimal_fields`. A full column it does not
    take (mostly exponents or long mantissas, ``nan``, spaces) is read by one
    ``np.loadtxt`` of those columns (``usecols``). None when a line does not have
    ``n_fields`` fields, when a column with empty fields is not plain decimals, or when
    a field is not a number.
    """
    buf = np.frombuffer(block, dtype=np.uint8)
    feeds = buf == ord("\n")
    flat_ends = np.flatnonzero((buf == ord(",")) | feeds)  # where fields end
    if flat_ends.size % n_fields:
        return None
    ends = flat_ends.reshape(-1, n_fields)
    # each line's last field ends at a line feed, and there are no others
    if np.count_nonzero(feeds) != ends.shape[0] or not (buf[ends[:, -1]] == ord("\n")).all():
        return None
    starts = np.concatenate(([0], flat_ends[:-1] + 1)).reshape(ends.shape)
    # the bytes with _DECIMAL_WIDTH zeros before them: a field's last _DECIMAL_WIDTH bytes
    # are then always there to read (np.take without bounds clipping: twice as fast)
    padded = np.concatenate((np.zeros(_DECIMAL_WIDTH, dtype=np.uint8), buf))
    columns: list = []  # a column's values, or its index for loadtxt
    for j in kept:
        first, last = starts[:, j], ends[:, j]
        filled = last > first
        if filled.all():
            values = None
            if _looks_decimal(block, first, last):  # else straight to loadtxt
                values = _decimal_fields(block, padded, first, last)
            columns.append(j if values is None else values)
            continue
        column = np.full(first.size, np.nan)
        if filled.any():
            values = _decimal_fields(block, padded, first[filled], last[filled])
            if values is None:
                return None
            column[filled] = values
        columns.append(column)
    return _loaded_columns(block, columns)


#: Fields of a column looked at first, to leave a column of other numbers to loadtxt at once.
_HEAD_FIELDS = 32
_DECIMAL = re.compile(rb"[+-]?[0-9]*\.?[0-9]*")


def _looks_decimal(block: bytes, starts, ends) -> bool:
    """False when more than :data:`_FLOAT_FRACTION` of a column's first fields are not
    ``[+-]digits[.digits]`` of at most :data:`_DECIMAL_WIDTH` characters (a column of
    exponents or ``%.17g``: numpy's loadtxt reads it faster than the decimal reader's
    fallback to ``float``). Only a guess of the speed: the decimal reader checks every
    field itself."""
    fields = [
        block[a:b] for a, b in zip(starts[:_HEAD_FIELDS].tolist(), ends[:_HEAD_FIELDS].tolist())
    ]
    odd = sum(len(f) > _DECIMAL_WIDTH + 1 or _DECIMAL.fullmatch(f) is None for f in fields)
    return odd <= _FLOAT_FRACTION * len(fields)


def _loaded_columns(block: bytes, columns: list) -> list[np.ndarray] | None:
    """``columns`` with each column index in it replaced by that column of the block, all
    of them read by one ``np.loadtxt`` (None if a field is not a number)."""
    refused = [j for j in columns if isinstance(j, int)]
    if not refused:
        return columns
    try:
        rows = load_text(block, usecols=refused)
    except ValueError:
        return None
    loaded = dict(zip(refused, rows.T))
    return [loaded[j] if isinstance(j, int) else j for j in columns]


#: Digits and point of the longest field :func:`_decimal_fields` reads itself.
_DECIMAL_WIDTH = 16
#: A column of which more than this fraction goes to ``float`` is left to ``loadtxt``.
_FLOAT_FRACTION = 0.125
_POWERS_OF_TEN = 10.0 ** np.arange(_DECIMAL_WIDTH)


def _decimal_fields(block: bytes, padded: np.ndarray, starts, ends) -> np.ndarray | None:
    """The numbers ``float(block[starts[i]:ends[i]])`` of non-empty fields, or None.

    ``padded`` holds the bytes of ``block`` after :data:`_DECIMAL_WIDTH` zeros.

    A field ``[+-]digits[.digits]`` of at most :data:`_DECIMAL_WIDTH` digits and point
    is read in numpy (:func:`_digit_rows`): its digits, summed pairwise, give the integer
    ``m`` they spell, and the number is ``m / 10^f`` for ``f`` digits after the point.
    With ``m < 2^53`` and ``f <= 15`` both are exact floats and the one division is
    correctly rounded, so the value is the correctly rounded decimal, as ``float`` and
    ``strtod`` give (Clinger's fast path). Any other field (an exponent, a longer
    mantissa) goes to ``float``; None when one holds other bytes than
    :data:`_NUMBER_BYTES` or ``float`` refuses it, or when more than
    :data:`_FLOAT_FRACTION` of the fields are such.
    """
    first = np.take(padded, starts + _DECIMAL_WIDTH)
    negative = first == ord("-")
    size = ends - starts - (negative | (first == ord("+")))  # digits and the point
    rows, after, odd = _digit_rows(padded, ends, size)
    pairs = rows[0::2] * np.uint8(10) + rows[1::2]
    quads = pairs[0::2].astype(np.uint16) * np.uint16(100) + pairs[1::2]
    octets = quads[0::2].astype(np.uint32) * np.uint32(10_000) + quads[1::2]
    mantissa = octets[0].astype(np.int64) * 100_000_000 + octets[1]
    odd |= mantissa >= 2**53
    values = mantissa.astype(float)
    values /= np.take(_POWERS_OF_TEN, after)
    np.negative(values, out=values, where=negative)
    others = np.flatnonzero(odd)
    if others.size > _FLOAT_FRACTION * starts.size:
        return None
    fields = [block[a:b] for a, b in zip(starts[others].tolist(), ends[others].tolist())]
    if b"".join(fields).translate(None, _NUMBER_BYTES):
        return None  # e.g. "nan" or a space: left to loadtxt
    try:
        values[others] = [float(field) for field in fields]
    except ValueError:
        return None
    return values


def _digit_rows(padded: np.ndarray, ends, size) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(digits, f, odd)`` of the fields ending at ``ends`` with ``size`` digits and point.

    ``digits`` has shape (:data:`_DECIMAL_WIDTH`, n_fields): row ``r`` the digit of
    place ``10^(15 - r)`` of the integer the field's digits spell (the point taken out,
    zeros above its first digit); ``f`` the digits after the point (0 without one);
    ``odd`` marks the fields that are not ``digits[.digits]`` of at most
    :data:`_DECIMAL_WIDTH` characters (their rows and ``f`` are meaningless).
    """
    width = min(int(size.max()), _DECIMAL_WIDTH)
    size8 = np.minimum(size, _DECIMAL_WIDTH + 1).astype(np.uint8)
    rows = np.zeros((_DECIMAL_WIDTH, ends.size), dtype=np.uint8)
    odd = size8 > _DECIMAL_WIDTH
    after = np.zeros(ends.size, dtype=np.uint8)
    points = np.zeros(ends.size, dtype=np.uint8)
    at = ends + (_DECIMAL_WIDTH - width)  # in ``padded``
    for j in range(width):  # the character ``width - j`` before the field's end
        row = rows[_DECIMAL_WIDTH - width + j]
        np.take(padded, at, out=row)
        at += 1
        inside = size8 > width - 1 - j
        row -= np.uint8(ord("0"))
        point = row == np.uint8((ord(".") - ord("0")) % 256)
        point &= inside
        points += point
        after += point * np.uint8(width - 1 - j)
        inside &= ~point
        odd |= (row > 9) & inside
        row *= inside
    odd |= (points > 1) | (size8 == points)  # two points, or no digit
    np.minimum(after, _DECIMAL_WIDTH - 1, out=after)
    # the point's row holds 0: the rows above it (row 15 - f and up) move one place down
    shifted = np.where(points > 0, after, _DECIMAL_WIDTH)
    for r in range(_DECIMAL_WIDTH - 1, 0, -1):
        np.copyto(rows[r], rows[r - 1], where=shifted <= _DECIMAL_WIDTH - 1 - r)
    rows[0] *= points == 0
    return rows, after, odd


def load_text(block: bytes, usecols=None) -> np.ndarray:
    """``np.loadtxt`` of comma-separated plain lines: a 2-D float array, one row a line.

    ``usecols`` picks columns as in ``np.loadtxt``. No comment character; an empty field
    or a field that is not a number raises ``ValueError`` (:func:`plain_rows` fills empty
    fields first).
    """
    return np.loadtxt(
        io.BytesIO(block),  # the bytes decoded by numpy as it reads (a fifth faster than str)
        encoding="ascii",
        delimiter=",",
        comments=None,
        ndmin=2,
        dtype=float,
        usecols=usecols,
    )


def _parse_filled_block(block: bytes) -> np.ndarray | None:
    """The rows of a block of plain lines as floats (empty fields NaN), or None."""
    # Empty fields become "nan" for numpy's parser (two passes fill runs of commas).
    filled = block.replace(b",,", b",nan,").replace(b",,", b",nan,")
    filled = filled.replace(b"\n,", b"\nnan,").replace(b",\n", b",nan\n")
    filled = b"nan" + filled if filled.startswith(b",") else filled
    try:
        return load_text(filled)
    except ValueError:
        return None
