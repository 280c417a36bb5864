"""hcobs._files.number_rows: the text of every float is Python's ``"%.<digits>g" % value``.

The reference is CPython's own %-formatting (correctly rounded decimal conversion,
C ``printf`` %g rules), applied value by value; number_rows formats with numpy and
must give the same bytes, for millions of values across the whole float range: random
magnitudes, powers of ten and their neighbours, decimal half-way cases at the printed
digit (the hard cases of rounding), mantissas that round up to the next power of ten,
negative zero, subnormals, the largest floats, integers, NaN and infinities.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import hcobs._files as files
from hcobs._files import number_rows

DIGITS = (6, 9, 10, 12, 15, 17)


def python_rows(columns, digits: int, delimiter: str = ",") -> str:
    """The reference: one Python %-format per value, empty for NaN and inf."""
    fmt = f"%.{digits}g"
    fields = [[fmt % v if math.isfinite(v) else "" for v in c.tolist()] for c in columns]
    return "".join(delimiter.join(row) + "\n" for row in zip(*fields))


def hard_values(digits: int, rng: np.random.Generator) -> np.ndarray:
    """Values at the edges of decimal rounding for ``digits`` significant digits."""
    exponents = np.arange(-325, 309)
    with np.errstate(over="ignore"):
        powers = 10.0 ** exponents.astype(float)
    powers = powers[np.isfinite(powers) & (powers > 0)]
    neighbours = np.concatenate(
        [powers, np.nextafter(powers, 0), np.nextafter(powers, np.inf), -powers]
    )
    # Decimal ties at the last printed digit, (n + 0.5) * 10**(e - digits + 1), and the
    # values just beside them; mantissas 10**digits - 0.5 that round up a decade.
    n = rng.integers(10 ** (digits - 1), 10**digits, 100_000).astype(float)
    e = rng.integers(-30, 30, n.size)
    with np.errstate(over="ignore", under="ignore"):
        ties = (n + 0.5) * 10.0 ** (e - digits + 1).astype(float)
        round_up = (10.0**digits - 0.5) * 10.0 ** (e - digits + 1).astype(float)
    ties = np.concatenate([ties, np.nextafter(ties, 0), np.nextafter(ties, np.inf), round_up])
    steps = np.arange(-20_000, 20_000) * 0.5e-9  # 0.5e-9 steps: ties at 9 digits
    special = np.array(
        [
            0.0,
            -0.0,
            np.nan,
            np.inf,
            -np.inf,
            -np.nan,
            1e-5,
            1e-4,
            9.9999999995,
            0.5,
            5e-324,
            -5e-324,
            2.2250738585072014e-308,
            1.7976931348623157e308,
            -1.7976931348623157e308,
            2.0**53,
            2.0**53 + 2,
            1e16,
            123456789012345678.0,
            0.1,
            0.2,
            0.3,
            1 / 3,
        ]
    )
    subnormals = rng.random(10_000) * 2.2250738585072014e-308
    integers = np.concatenate([np.arange(-50_000, 50_000), rng.integers(-(2**62), 2**62, 10_000)])
    return np.concatenate([neighbours, ties, steps, special, subnormals, integers.astype(float)])


def random_values(rng: np.random.Generator, size: int) -> np.ndarray:
    """Random magnitudes over the whole range, and the sizes hcobs writes."""
    sign = rng.choice([-1.0, 1.0], size)
    wide = sign * 10.0 ** rng.uniform(-40, 40, size)
    extreme = sign[: size // 10] * 10.0 ** rng.uniform(-323, 308, size // 10)
    typical = np.concatenate(
        [
            1e-3 * rng.standard_normal(size // 4),
            1e-4 * (1 + rng.random(size // 4)),
            0.05 * np.arange(size // 4),
            np.round(rng.standard_normal(size // 4), 3),
        ]
    )
    return np.concatenate([wide, extreme, typical])


@pytest.mark.parametrize("digits", DIGITS)
def test_number_rows_equals_python_percent_g(digits):
    rng = np.random.default_rng(digits)
    values = np.concatenate([random_values(rng, 300_000), hard_values(digits, rng)])
    values = values[rng.permutation(values.size)]
    values = values[: values.size // 3 * 3]
    columns = list(values.reshape(-1, 3).T)
    assert "".join(number_rows(columns, digits=digits)) == python_rows(columns, digits)


@pytest.mark.parametrize("digits", [1, 2, 3, 4, 5, 7, 8, 11, 13, 14, 16, 0])
def test_other_digit_counts(digits):
    rng = np.random.default_rng(100 + digits)
    values = np.concatenate([random_values(rng, 20_000), hard_values(max(digits, 1), rng)[::20]])
    columns = [values[: values.size // 2], values[values.size // 2 : values.size // 2 * 2]]
    assert "".join(number_rows(columns, digits=digits)) == python_rows(columns, digits)


@pytest.mark.parametrize("delimiter", [" ", "\t", ";", " | "])
def test_delimiters(delimiter):
    rng = np.random.default_rng(7)
    columns = [rng.standard_normal(5000), np.where(rng.random(5000) < 0.5, np.nan, 1.5)]
    assert "".join(number_rows(columns, digits=9, delimiter=delimiter)) == python_rows(
        columns, 9, delimiter
    )


def test_one_column_and_no_rows():
    column = np.array([1.0, np.nan, -0.0, 1e-300])
    assert "".join(number_rows([column], digits=10)) == "1\n\n-0\n1e-300\n"
    assert list(number_rows([np.zeros(0), np.zeros(0)], digits=9)) == []
    assert list(number_rows([], digits=9)) == []


def test_pieces_of_chunk_rows(monkeypatch):
    """The text comes in pieces of CHUNK_ROWS rows, each ending a row."""
    monkeypatch.setattr(files, "CHUNK_ROWS", 1000)
    monkeypatch.setattr(files, "_BLOCK_FIELDS", 333)  # blocks that split rows
    rng = np.random.default_rng(3)
    columns = [rng.standard_normal(2500), rng.standard_normal(2500)]
    pieces = list(number_rows(columns, digits=9))
    assert [piece.count("\n") for piece in pieces] == [1000, 1000, 500]
    assert all(piece.endswith("\n") for piece in pieces)
    assert "".join(pieces) == python_rows(columns, 9)


def test_integer_and_list_columns():
    """Columns that are not float arrays (integers, objects) are read as floats, like before."""
    text = "".join(number_rows([np.arange(3), np.array([0.5, 0.25, 2.0], dtype=object)], digits=9))
    assert text == "0,0.5\n1,0.25\n2,2\n"
