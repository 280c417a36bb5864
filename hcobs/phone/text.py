"""Phone apps' text tables: decoding, delimiter and decimal sniffing, fast numeric columns.

The apps write delimited text in a handful of dialects, all read here:

- **Encoding**: UTF-8 with or without a byte-order mark, UTF-16 with a BOM, else
  cp1252 (AndroSensor writes ``m/s²`` and ``°`` in cp1252). Binary content (NUL
  bytes, images, zips, databases) is refused as "not a text table".
- **Delimiter**: ``,``, ``;`` or tab, sniffed from the header line (the most
  frequent outside quotes; tab before ``;`` before ``,`` on a tie).
- **Decimal separator**: ``.`` or ``,`` (phyphox's "semicolon, decimal comma" and
  "tab, decimal comma" variants), sniffed from the first data lines; a comma file
  is always decimal point. A decimal comma in a decimal-point file is refused,
  naming its line and column.
- **Header names**: surrounding whitespace and double quotes stripped (phyphox
  quotes every name; AndroSensor leaves trailing spaces), and phyphox's leading
  ``'`` before a name starting with ``= + - @`` (its spreadsheet-injection guard)
  removed.
- **Cells**: ``NaN`` (phyphox's padding of shorter columns) and empty cells are
  NaN; lines end in ``\\n``, ``\\r\\n`` or ``\\r``; a last line cut short (an app
  killed while writing) is dropped and counted in :attr:`Table.dropped_rows`.

A plain table (no quotes, every line with the header's number of cells, numbers
or empty cells only) is parsed by numpy straight from its bytes, every column at
once in blocks of a few MB, on the first :meth:`Table.number` (the recording
reader's parser, :func:`hcobs._plain_table.plain_rows`): no Python string is
made per cell (a list of cells held several times the file's size). Any other
table is split into cells (one ``str.split`` of the whole body when every line has
the header's number of cells) and its numbers are parsed a column at a time by
numpy from the list of cells; this path also names a bad cell. An unparseable cell
is an :class:`hcobs.InputError` naming the file, line, column and cell.

Examples
--------
>>> table = read_table('"Time (s)";"Acceleration x (m/s^2)"\\n0,5;9,81\\n1,0;NaN\\n', "a.csv")
>>> table.header, table.delimiter, table.decimal
(('Time (s)', 'Acceleration x (m/s^2)'), ';', ',')
>>> table.number(table.find("acceleration x"))
array([9.81,  nan])
"""

from __future__ import annotations

import csv
import io
import re
from dataclasses import dataclass, field
from functools import cached_property
from typing import Literal, overload

import numpy as np

from hcobs._plain_table import load_text, plain_rows
from hcobs._validation import InputError

__all__ = ["Table", "decode_text", "read_member_table", "read_table"]

#: How many leading bytes are inspected for binary content.
_SNIFF_BYTES = 65536
#: Signatures of binary formats met instead of a CSV (image, zip, database, PDF).
_BINARY_MAGIC = (b"\x89PNG", b"\xff\xd8\xff", b"GIF8", b"PK\x03\x04", b"SQLite format 3", b"%PDF")
#: Control bytes that never occur in text (all below 0x20 except tab, LF, FF, CR, and SUB).
_CONTROL = bytes(b for b in range(32) if b not in (9, 10, 12, 13, 26))
_DELIMITERS = ("\t", ";", ",")
_QUOTED = re.compile(r'"[^"]*"')
_DECIMAL_COMMA = re.compile(r"\d,\d")
_DECIMAL_POINT = re.compile(r"\d\.\d")


def decode_text(data: bytes, source: str) -> str:
    """Decode a text file's bytes: UTF-8 (BOM or not), UTF-16 with a BOM, else cp1252.

    Parameters
    ----------
    data : bytes
        The file's content.
    source : str
        The file's name, for messages.

    Returns
    -------
    str
        The text, without a byte-order mark.

    Raises
    ------
    InputError
        ``"<source>: not a text table (binary content)"`` for NUL or other control
        bytes, or an image/zip/database signature; a message naming the first
        undecodable byte when the content is neither UTF-8 nor cp1252.

    Examples
    --------
    >>> decode_text("m/s²".encode("cp1252"), "a.csv")
    'm/s²'
    """
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        try:
            return data.decode("utf-16")
        except UnicodeDecodeError:
            raise InputError(f"{source}: not a text table (broken UTF-16)") from None
    head = data[:_SNIFF_BYTES]
    binary = data.startswith(_BINARY_MAGIC) or b"\x00" in data
    if binary or len(head.translate(None, delete=_CONTROL)) < len(head):
        raise InputError(f"{source}: not a text table (binary content)")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        pass
    try:
        return data.decode("cp1252")
    except UnicodeDecodeError as error:
        byte = data[error.start]
        raise InputError(
            f"{source}: not UTF-8 or cp1252 text (byte 0x{byte:02x} at offset {error.start})"
        ) from None


@dataclass(frozen=True, eq=False)
class Table:
    """A delimited text table: a header of names and its cells, parsed per column on demand.

    Made by :func:`read_table`.

    Attributes
    ----------
    source : str
        The file's name, for messages.
    header : tuple of str
        The column names, cleaned (quotes, outer whitespace and phyphox's ``'``
        guard removed; a trailing empty name from a trailing delimiter dropped).
    delimiter, decimal : str
        The dialect read.
    n_rows : int
        Data rows.
    dropped_rows : int
        Rows dropped: 1 when the last line was cut short, else 0.
    """

    source: str
    header: tuple[str, ...]
    delimiter: str
    decimal: str
    n_rows: int
    dropped_rows: int
    _split: list[str] | None = field(repr=False)  # row-major cells, or None: split _body
    _body: str = field(repr=False)  # the data lines ("\n"-separated, none at the end)
    _width: int = field(repr=False)
    _first_line: int = field(repr=False)  # file line number of the first data row
    _lines: np.ndarray | None = field(repr=False)  # per-row line numbers when irregular

    @overload
    def find(self, *prefixes: str, required: Literal[True] = ...) -> str: ...

    @overload
    def find(self, *prefixes: str, required: bool) -> str | None: ...

    def find(self, *prefixes: str, required: bool = True) -> str | None:
        """The header name matching the first of ``prefixes`` that matches any.

        Matching is case-insensitive on whitespace-normalised text; for each prefix
        an exact name wins over a longer one (``speed`` finds ``speed``, not
        ``speedAccuracy``), then the first name in header order that starts with it.

        Raises
        ------
        InputError
            None matched and ``required``: names the file, the prefixes and the header.
        """
        names = [_normalise(name) for name in self.header]
        for prefix in prefixes:
            wanted = _normalise(prefix)
            for candidates in ([n == wanted for n in names], [n.startswith(wanted) for n in names]):
                if any(candidates):
                    return self.header[candidates.index(True)]
        if required:
            wanted_text = " or ".join(repr(p) for p in prefixes)
            raise InputError(
                f"{self.source}: no column {wanted_text}; the header has {', '.join(self.header)}"
            )
        return None

    def text(self, name: str) -> list[str]:
        """The cells of column ``name``, whitespace-stripped strings."""
        return [cell.strip() for cell in self._column(name)]

    def number(self, name: str) -> np.ndarray:
        """Column ``name`` as floats; ``NaN`` and empty cells are NaN.

        Raises
        ------
        InputError
            A cell that is not a number, with the file, line, column and cell (a
            decimal comma in a decimal-point file is named as such).
        """
        index = self._index(name)
        if self._plain_numbers is not None:  # a copy: the caller may write into it
            return self._plain_numbers[index].copy()
        cells = self._column(name)
        if self.decimal == ",":
            cells = [cell.replace(",", ".") for cell in cells]
        try:  # numpy parses a list of str at the speed of float(), without a Python loop
            return np.array(cells, dtype=float)
        except ValueError:
            pass
        cells = [cell if cell.strip() else "nan" for cell in cells]
        try:
            return np.array(cells, dtype=float)
        except ValueError:
            raise InputError(self._first_bad_cell(name)) from None

    @cached_property
    def _plain_numbers(self) -> list[np.ndarray] | None:
        """Every column as floats when the body is plain numbers (see the module docstring).

        None when it is not (quotes, ragged lines, a text or bad cell): the cells then
        go through :meth:`number`'s per-column path, which names a bad cell.
        """
        if self._split is not None or not self._body:
            return None
        # The recording parser reads comma-delimited, decimal-point bytes (and refuses
        # any other than printable ASCII): map the dialect onto it (a stray comma in a
        # ";" or tab file becomes an extra cell, which it refuses).
        data = self._body.encode("utf-8")
        if self.delimiter != ",":
            to = b".," if self.decimal == "," else b",,"
            data = data.translate(bytes.maketrans(b"," + self.delimiter.encode(), to))
        if b"\n\n" not in data:  # (numpy would skip a blank line of a one-column table)
            try:  # no empty cell: one loadtxt of the whole body, the fastest
                rows = load_text(data)
                if rows.shape == (self.n_rows, self._width):
                    return list(rows.T)
            except ValueError:  # an empty or bad cell, or a byte that is not ASCII
                pass
        return plain_rows(io.BytesIO(data), self._width, list(range(self._width)))

    @cached_property
    def _cells(self) -> list[str]:
        """Row-major cells, ``_width`` a row (a regular body split on first use)."""
        if self._split is not None:
            return self._split
        return self._body.replace("\n", self.delimiter).split(self.delimiter)

    def _first_bad_cell(self, name: str) -> str:
        for row, cell in enumerate(self._column(name)):
            cell = cell.strip()
            try:
                float(cell.replace(",", ".") if self.decimal == "," else cell or "nan")
            except ValueError:
                return self._bad_cell(name, row, cell)
        return f"{self.source}: column {name!r} is not numeric"

    def _column(self, name: str) -> list[str]:
        index = self._index(name)
        return self._cells[index :: self._width]

    def _index(self, name: str) -> int:
        if name in self.header:
            return self.header.index(name)
        names = [_normalise(n) for n in self.header]
        if _normalise(name) in names:
            return names.index(_normalise(name))
        raise InputError(
            f"{self.source}: no column {name!r}; the header has {', '.join(self.header)}"
        )

    def _bad_cell(self, name: str, row: int, cell: str) -> str:
        line = self._first_line + row if self._lines is None else int(self._lines[row])
        where = f"{self.source}: line {line}, column {name!r}"
        if self.decimal == "." and _DECIMAL_COMMA.search(cell):
            return f"{where}: {cell!r} has a decimal comma, but the file uses decimal points"
        shown = cell if len(cell) <= 40 else cell[:37] + "..."
        return f"{where}: expected a number, got {shown!r}"


def read_table(
    text: str, source: str, *, delimiter: str | None = None, decimal: str | None = None
) -> Table:
    """Split a delimited text table into its header and cells (dialect sniffed).

    Parameters
    ----------
    text : str
        The decoded file (:func:`decode_text`).
    source : str
        The file's name, for messages.
    delimiter : {",", ";", "\\t"} or None
        The cell delimiter; None sniffs it from the header line.
    decimal : {".", ","} or None
        The decimal separator; None sniffs it from the first data lines.

    Returns
    -------
    Table

    Raises
    ------
    InputError
        An empty file, or a data line whose number of cells differs from the
        header's (other than a cut-short last line), naming the line.
    """
    if "\r" in text:
        text = text.replace("\r\n", "\n").replace("\r", "\n")
    if delimiter not in (None, *_DELIMITERS) or decimal not in (None, ".", ","):
        raise InputError(
            f"delimiter must be ',', ';' or '\\t' and decimal '.' or ','; got "
            f"{delimiter!r} and {decimal!r}"
        )
    stripped = text.lstrip("\n")
    if not stripped or stripped.isspace():
        raise InputError(f"{source}: an empty file")
    first_line = len(text) - len(stripped) + 1  # file line number of the header
    header_line, body = _header_and_body(stripped)
    delimiter = _sniff_delimiter(header_line) if delimiter is None else delimiter
    names = _header_names(header_line, delimiter)
    decimal = _sniff_decimal(body, delimiter) if decimal is None else decimal
    width = len(names)
    loose_last = width > 1 and names[-1] == ""
    if _is_regular(body, delimiter, width):  # cells split only if asked for (Table._cells)
        cells, lines, dropped, n_rows = None, None, 0, body.count("\n") + 1
    else:
        cells, lines, dropped = _split_body(
            body, delimiter, width, source, first_line + 1, loose_last
        )
        n_rows = len(cells) // width
    while names and names[-1] == "":
        names.pop()
    return Table(
        source,
        tuple(names),
        delimiter,
        decimal,
        n_rows,
        dropped,
        cells,
        body,
        width,
        first_line + 1,
        lines,
    )


def read_member_table(source, name: str, **dialect) -> Table:
    """Read member ``name`` of an :class:`hcobs.phone.source.ExportSource` as a table.

    ``dialect`` is passed to :func:`read_table`; the table's ``source`` is the
    member's label (``export.zip/Gyroscope.csv``).
    """
    label = source.label(name)
    return read_table(decode_text(source.read(name), label), label, **dialect)


def _header_and_body(text: str) -> tuple[str, str]:
    """The first line and the lines after it without the trailing line breaks.

    Slices, not ``partition`` and ``rstrip``: each of those copies the whole text
    (tens of MB for a long stream).
    """
    header_end = text.find("\n")
    if header_end < 0:
        return text, ""
    body_end = len(text)
    while body_end > header_end and text[body_end - 1] == "\n":
        body_end -= 1
    return text[:header_end], text[header_end + 1 : body_end]


def _normalise(name: str) -> str:
    return " ".join(name.split()).lower()


def _sniff_delimiter(header_line: str) -> str:
    unquoted = _QUOTED.sub("", header_line)
    counts = [unquoted.count(d) for d in _DELIMITERS]
    return _DELIMITERS[counts.index(max(counts))] if max(counts) > 0 else ","


def _sniff_decimal(body: str, delimiter: str) -> str:
    if delimiter == ",":
        return "."
    # Quoted cells are text (phyphox's meta/time.csv quotes a date with "20.250"), not numbers.
    sample = _QUOTED.sub("", body[:20000])
    if _DECIMAL_COMMA.search(sample) and not _DECIMAL_POINT.search(sample):
        return ","
    return "."


def _header_names(header_line: str, delimiter: str) -> list[str]:
    cells = next(csv.reader([header_line], delimiter=delimiter))
    names = [cell.strip().strip('"').strip() for cell in cells]
    return [name[1:] if name[:2] in ("'=", "'+", "'-", "'@") else name for name in names]


def _is_regular(body: str, delimiter: str, width: int) -> bool:
    """Whether the unquoted ``body`` splits into its lines' count times ``width`` cells."""
    if not body or '"' in body:
        return False
    return body.count(delimiter) == (body.count("\n") + 1) * (width - 1)


def _split_body(
    body: str, delimiter: str, width: int, source: str, first_line: int, loose_last: bool
):
    """Row-major cells and per-row line numbers of an irregular body, rows dropped."""
    if not body:
        return [], None, 0
    if '"' in body:
        rows = list(csv.reader(body.split("\n"), delimiter=delimiter))
        return _regularise(rows, width, source, first_line, loose_last)
    rows = [line.split(delimiter) for line in body.split("\n")]
    return _regularise(rows, width, source, first_line, loose_last)


def _regularise(rows: list[list[str]], width: int, source: str, first_line: int, loose_last: bool):
    """Drop blank lines and a cut-short last line; refuse other ragged lines.

    A trailing delimiter that only the rows have (an empty extra cell) is ignored,
    and so is one that only the header has (``loose_last``: its last name is empty).
    """
    kept = []
    for i, row in enumerate(rows):
        if not any(cell.strip() for cell in row):
            continue
        if len(row) == width + 1 and not row[-1].strip():
            row = row[:-1]
        elif loose_last and len(row) == width - 1:
            row = [*row, ""]
        kept.append((i, row))
    dropped = 0
    if kept and len(kept[-1][1]) < width:
        kept.pop()
        dropped = 1
    for i, row in kept:
        if len(row) != width:
            raise InputError(
                f"{source}: line {first_line + i} has {len(row)} cells, the header has {width}"
            )
    cells = [cell for _, row in kept for cell in row]
    lines = np.array([first_line + i for i, _ in kept], dtype=int)
    return cells, lines, dropped
