"""read_recording streams the file in blocks: the blocks must give what the line reader gives.

The reference is hcobs's line-by-line reader (``_read_table_by_line``) on the same text,
and for the values Python's ``float`` of each field; the files are built to the layout
of the module docstring (``# key: value`` head, header, one row per line, empty = NaN).
"""

from __future__ import annotations

import numpy as np
import pytest

import hcobs._plain_table as table
import hcobs.recordings.recording as module
from hcobs._validation import InputError
from hcobs.recordings.recording import RECORDING_COLUMNS, read_recording

HEADER = "t_s,acc_mps2,gyro_radps,speed_mps"


def _rows(n: int) -> list[str]:
    """Rows as hcobs writes them (%.10g), a GPS fix on one row in 100."""
    return [
        f"{0.01 * i:.10g},{np.sin(i):.10g},{1e-3 * i:.10g},{'8' if i % 100 == 0 else ''}"
        for i in range(n)
    ]


def _same_as_line_reader(path, text: str) -> None:
    metadata, columns, lines = module._read_table(path, RECORDING_COLUMNS)
    by_line = module._read_table_by_line(text, path, RECORDING_COLUMNS, ())
    assert metadata == by_line[0]
    np.testing.assert_array_equal(lines, by_line[2])
    for name in RECORDING_COLUMNS:
        np.testing.assert_array_equal(columns[name], by_line[1][name])


@pytest.mark.parametrize("block_chars", [64, 1000, 4096])
def test_blocks_of_any_size_read_as_the_line_reader(tmp_path, monkeypatch, block_chars):
    monkeypatch.setattr(table, "_BLOCK_CHARS", block_chars)
    text = (
        "# hcobs recording v1\n# vehicle: table3\n" + HEADER + "\n" + "\n".join(_rows(3000)) + "\n"
    )
    path = tmp_path / "drive.csv"
    path.write_text(text)
    _same_as_line_reader(path, text)
    rec = read_recording(path)
    assert rec.n_samples == 3000
    assert rec.acc_mps2[1234] == float(f"{np.sin(1234):.10g}")
    assert np.count_nonzero(~np.isnan(rec.speed_mps)) == 30


def test_a_line_longer_than_a_block_and_no_final_line_feed(tmp_path, monkeypatch):
    monkeypatch.setattr(table, "_BLOCK_CHARS", 16)
    long_zero = "0." + "0" * 100  # a 102-character field: longer than a block
    text = f"{HEADER}\n0,{long_zero},0,8\n0.01,1.5,2,\n0.02,2.5,3,9"
    path = tmp_path / "drive.csv"
    path.write_text(text)
    _same_as_line_reader(path, text)
    np.testing.assert_array_equal(read_recording(path).acc_mps2, [0.0, 1.5, 2.5])


def test_crlf_file_is_read_by_blocks_like_lf(tmp_path, monkeypatch):
    text = HEADER + "\n" + "\n".join(_rows(500)) + "\n"
    lf, crlf = tmp_path / "lf.csv", tmp_path / "crlf.csv"
    lf.write_bytes(text.encode())
    crlf.write_bytes(text.replace("\n", "\r\n").encode())

    def refuse(*args):
        raise AssertionError("the line-by-line reader was used for a plain file")

    monkeypatch.setattr(module, "_read_table_by_line", refuse)
    a, b = read_recording(lf), read_recording(crlf)
    for name in RECORDING_COLUMNS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_not_utf8_metadata_fails_as_before(tmp_path):
    path = tmp_path / "drive.csv"
    path.write_bytes(b"# vehicle: caf\xe9\n" + HEADER.encode() + b"\n0,0,0,8\n0.01,0,0,\n")
    with pytest.raises(UnicodeDecodeError):  # what Path.read_text raises, as before
        read_recording(path)


def test_bad_field_after_many_blocks_is_named_by_line(tmp_path, monkeypatch):
    monkeypatch.setattr(table, "_BLOCK_CHARS", 256)
    rows = _rows(400)
    rows[333] = rows[333].replace(",", ",x", 1)
    path = tmp_path / "drive.csv"
    path.write_text(HEADER + "\n" + "\n".join(rows) + "\n")
    with pytest.raises(InputError, match="line 335, column acc_mps2: expected a number"):
        read_recording(path)


def _block(rng, n_rows: int, fill: list[float]) -> bytes:
    """Rows of len(fill) columns, column j filled on a fraction fill[j] of the rows
    (%.10g, %.17g and exponents mixed), empty elsewhere."""
    lines = []
    for i in range(n_rows):
        fields = []
        for j, fraction in enumerate(fill):
            if rng.random() >= fraction:
                fields.append("")
                continue
            value = rng.standard_normal() * 10.0 ** rng.integers(-8, 6)
            fields.append(f"{value:.10g}" if (i + j) % 3 else f"{value:.17g}")
        lines.append(",".join(fields))
    return ("\n".join(lines) + "\n").encode()


def _by_float(block: bytes) -> np.ndarray:
    """Python's float of every field of a block (empty = NaN), row by row: the reference."""
    return np.array(
        [
            [float(f) if f else np.nan for f in line.split(",")]
            for line in block.decode().splitlines()
        ]
    )


def test_sparse_columns_parse_as_the_filled_text():
    """Reference: Python's float of every field (the filled-text parser, `nan` written into
    the empty fields, agrees with it); sparse and dense columns and an empty column."""
    rng = np.random.default_rng(8)
    block = _block(rng, 3000, [1.0, 1.0, 0.01, 0.0, 0.1])
    expected = _by_float(block)
    parsed = table._parse_block(block, 5, list(range(5)))
    assert parsed is not None
    np.testing.assert_array_equal(np.column_stack(parsed), expected)
    np.testing.assert_array_equal(table._parse_filled_block(block), expected)
    # decimal text without exponents: the decimal reader takes the block itself
    plain = "".join(
        f"{0.01 * i:.10g},{rng.standard_normal() * 10.0 ** rng.integers(-3, 5):.10g},"
        f"{'8.25' if i % 100 == 0 else ''},-{rng.integers(0, 10**15)}\n"
        for i in range(3000)
    ).encode()
    decimal = table._decimal_columns(plain, 4, list(range(4)))
    assert decimal is not None
    np.testing.assert_array_equal(np.column_stack(decimal), _by_float(plain))


def test_blocks_the_sparse_parse_refuses_go_to_the_filled_parse():
    """A row with a field too many, a field that is not a number: None from the decimal
    reader (the filled parse or the line reader decides); a half-empty column it reads."""
    rng = np.random.default_rng(9)
    half = _block(rng, 200, [1.0, 0.5])
    taken = table._decimal_columns(half, 2, [0, 1])
    assert taken is None or np.array_equal(np.column_stack(taken), _by_float(half), equal_nan=True)
    assert table._decimal_columns(b"1,2\n3,4,5\n6,7\n", 2, [0, 1]) is None
    assert table._decimal_columns(b"1,2\n3,\n4,5e\n" + b"6,\n" * 30, 2, [0, 1]) is None
    assert table._decimal_columns(b"1,2\n3,\n4,x\n" + b"6,\n" * 30, 2, [0, 1]) is None
    assert table._decimal_columns(b"1,2\n3,\n4,nan\n" + b"6,\n" * 30, 2, [0, 1]) is None
    np.testing.assert_array_equal(
        np.column_stack(table._parse_block(half, 2, [0, 1])), _by_float(half)
    )


def test_a_bad_gps_fix_is_named_by_line(tmp_path, monkeypatch):
    monkeypatch.setattr(table, "_BLOCK_CHARS", 512)
    rows = _rows(400)
    rows[300] = rows[300] + "x"  # row 300 holds a fix: "8x"
    path = tmp_path / "drive.csv"
    path.write_text(HEADER + "\n" + "\n".join(rows) + "\n")
    with pytest.raises(InputError, match="line 302, column speed_mps: expected a number"):
        read_recording(path)
