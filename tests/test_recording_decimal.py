"""The recording reader's decimal parser (``_decimal_fields``) gives Python's ``float`` bitwise.

Reference: Python's ``float`` of each field (correctly rounded, like numpy's ``loadtxt``
that the reader used before), and for a whole file the fields as Python's ``csv`` module
splits them. Sign of zero and NaN positions are compared too.
"""

from __future__ import annotations

import csv

import numpy as np
import pytest

import hcobs._plain_table as module
from hcobs.recordings.recording import read_recording


def _fields(texts: list[str]) -> np.ndarray | None:
    """``_decimal_fields`` of ``texts`` laid out as one comma-separated line each."""
    block = "".join(f"{text}\n" for text in texts).encode()
    ends = np.flatnonzero(np.frombuffer(block, dtype=np.uint8) == ord("\n"))
    starts = np.concatenate(([0], ends[:-1] + 1))
    padded = np.concatenate(
        (np.zeros(module._DECIMAL_WIDTH, dtype=np.uint8), np.frombuffer(block, dtype=np.uint8))
    )
    return module._decimal_fields(block, padded, starts, ends)


def _assert_bitwise(values: np.ndarray, texts: list[str]) -> None:
    expected = np.array([float(text) for text in texts])
    np.testing.assert_array_equal(values.view(np.uint64), expected.view(np.uint64))


EDGES = [
    "0", "-0", "+0", "-0.0", "5.", ".5", "-.5", "+.5", "007", "-0.09432401986",
    "123456789012345", "1234567890123456", "9007199254740991", "9007199254740992",
    "9007199254740993", "99999999999999999", "0.000000000000001", "0.0000000000000001",
    "1.095376599e-05", "1E5", "-1e+05", "12345678901234567890.5", "8.333333333",
]  # fmt: skip


def test_edge_cases_equal_float_bitwise():
    """Signed zeros, bare points, 15-17 digit mantissas around 2^53, exponents (these and
    the longer fields go to ``float``)."""
    # the 1/8 limit of fields left to float: pad with ordinary numbers
    texts = EDGES + [f"{0.37 * i:.6f}" for i in range(200)]
    values = _fields(texts)
    assert values is not None
    _assert_bitwise(values, texts)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_decimals_equal_float_bitwise(seed):
    """Random digit strings of 1-16 characters, a point anywhere or none, a sign or none."""
    rng = np.random.default_rng(seed)
    texts = []
    for _ in range(5000):
        digits = "".join(map(str, rng.integers(0, 10, rng.integers(1, 16))))
        cut = int(rng.integers(0, len(digits) + 1))
        text = digits if rng.random() < 0.2 else f"{digits[:cut]}.{digits[cut:]}"
        texts.append(rng.choice(["", "-", "+"]) + text)
    values = _fields(texts)
    assert values is not None
    _assert_bitwise(values, texts)


@pytest.mark.parametrize(
    "bad", ["1.2.3", "-", ".", "+", "-.", "5e", "1-2", "--1", "+-1", "1 2", "nan", "inf", "0x10"]
)
def test_fields_that_are_not_decimals_are_refused(bad):
    """None (the block then goes to loadtxt or the line reader, which names the field)."""
    assert _fields(["1.5", bad, "2"]) is None


def test_a_column_mostly_left_to_float_goes_to_loadtxt():
    """More than an eighth of exponents: None (numpy's loadtxt reads such a block faster)."""
    assert _fields([f"{v:.3e}" for v in np.linspace(1, 2, 40)] + ["1.5"] * 40) is None


def test_a_file_reads_as_the_csv_module_splits_it(tmp_path):
    """A recording with %.10g, %.17g, exponents, signed zeros and sparse GPS fixes (CRLF
    line ends, no final newline): every column equal to float of the csv module's fields."""
    rng = np.random.default_rng(4)
    lines = ["# hcobs recording v1", "t_s,acc_mps2,gyro_radps,speed_mps"]
    for i in range(3000):
        acc = rng.standard_normal() * 10.0 ** rng.integers(-6, 3)
        gyro = "-0" if i % 97 == 0 else f"{rng.standard_normal() * 1e-3:.17g}"
        fix = f"{8 + rng.random():.10g}" if i % 100 == 0 else ""
        lines.append(f"{0.01 * i:.10g},{acc:.10g},{gyro},{fix}")
    path = tmp_path / "drive.csv"
    path.write_bytes("\r\n".join(lines).encode())
    with path.open(newline="") as handle:
        rows = [row for row in csv.reader(handle) if row and not row[0].startswith("#")][1:]
    expected = np.array([[float(f) if f else np.nan for f in row] for row in rows])
    recording = read_recording(path)
    got = np.column_stack(
        [recording.t_s, recording.acc_mps2, recording.gyro_radps, recording.speed_mps]
    )
    assert np.array_equal(got, expected, equal_nan=True)
    assert np.array_equal(np.signbit(got), np.signbit(expected))


def test_full_columns_of_other_numbers_go_to_one_loadtxt(monkeypatch):
    """A column of %.17g and one of exponents beside plain decimals and a sparse column:
    those two read by one loadtxt (usecols), every value Python's float (seed 7)."""
    rng = np.random.default_rng(7)
    lines = [
        f"{0.01 * i:.10g},{rng.standard_normal():.17g},{rng.standard_normal():.6e},"
        + (f"{8 + rng.random():.6f}" if i % 100 == 0 else "")
        for i in range(2000)
    ]
    block = ("\n".join(lines) + "\n").encode()
    calls = []
    load_text = module.load_text

    def counted(data, usecols=None):
        calls.append(None if usecols is None else list(usecols))
        return load_text(data, usecols=usecols)

    monkeypatch.setattr(module, "load_text", counted)
    columns = module._decimal_columns(block, 4, [0, 1, 2, 3])
    assert columns is not None and calls == [[1, 2]]
    expected = np.array([[float(f) if f else np.nan for f in line.split(",")] for line in lines])
    assert np.array_equal(np.column_stack(columns), expected, equal_nan=True)
