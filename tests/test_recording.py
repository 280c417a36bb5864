"""Tests of hcobs.recordings.recording: the Recording type, its CSV, and speed profiles.

Reference values: the format written by hand in the tests, closed forms of the
distance along a piecewise-linear speed (``v0 t + a t² / 2``), and exact
round trips at the written precision (10 significant digits).
"""

from __future__ import annotations

import io
import os

import numpy as np
import pytest

from hcobs import InputError
from hcobs.recordings.recording import (
    RECORDING_COLUMNS,
    Recording,
    read_recording,
    write_recording,
)
from hcobs.simulation.speed import SpeedProfile, read_speed_profile


def _recording(n=501, **extra):
    t = np.arange(n) * 0.01
    speed = np.full(n, np.nan)
    speed[::100] = 8.0 + 0.1 * np.arange(speed[::100].size)
    return Recording(
        t_s=t,
        acc_mps2=np.sin(7 * t),
        gyro_radps=1e-3 * np.cos(3 * t),
        speed_mps=speed,
        metadata={"vehicle": "table3", "location_m": "1.8"},
        **extra,
    )


def _write(tmp_path, text, name="rec.csv"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_round_trip_keeps_values_metadata_and_gps_gaps(tmp_path):
    rec = _recording(disp_m=np.linspace(0, 1e-2, 501), angle_rad=np.linspace(0, 1e-3, 501))
    path = tmp_path / "drive.csv"
    write_recording(path, rec)
    back = read_recording(path)
    for name in (*RECORDING_COLUMNS, "disp_m", "angle_rad"):
        np.testing.assert_allclose(
            getattr(back, name), getattr(rec, name), rtol=1e-9, atol=1e-300, equal_nan=True
        )
    assert dict(back.metadata) == {"vehicle": "table3", "location_m": "1.8"}
    assert np.isnan(back.speed_mps[1]) and back.gps_time_s.size == 6
    lines = path.read_text().splitlines()
    assert lines[0] == "# hcobs recording v1"
    assert "t_s,acc_mps2,gyro_radps,speed_mps,disp_m,angle_rad" in lines
    assert (
        lines[lines.index("t_s,acc_mps2,gyro_radps,speed_mps,disp_m,angle_rad") + 2].split(",")[3]
        == ""
    )  # no fix on the second row: an empty field


def test_speed_between_fixes_and_distance_are_exact_for_a_linear_speed():
    # Closed form: v = 8 + 0.1 t (fixes at 0, 1, ... 5 s), s = 8 t + 0.05 t^2.
    rec = _recording()
    t = rec.t_s
    np.testing.assert_allclose(rec.speed_at_samples(), 8 + 0.1 * t, rtol=1e-14)
    np.testing.assert_allclose(rec.distance_m(), 8 * t + 0.05 * t**2, rtol=1e-13)
    assert (rec.n_samples, rec.sample_rate_hz, rec.is_uniform) == (501, 100.0, True)
    assert rec.duration_s == pytest.approx(5.0)
    assert "501 samples at 100 Hz" in rec.describe()


def test_sample_and_hold_speed_column_reads_as_fixes_on_every_row(tmp_path):
    text = "t_s,acc_mps2,gyro_radps,speed_mps\n0,0,0,5\n0.01,0.1,0,5\n0.02,0.2,0,5\n"
    rec = read_recording(_write(tmp_path, text))
    assert rec.gps_time_s.size == 3
    np.testing.assert_allclose(rec.distance_m(), [0, 0.05, 0.1])


def test_columns_in_another_order_and_extra_columns(tmp_path):
    text = "# phone: test\nspeed_mps,t_s,temp_c,gyro_radps,acc_mps2\n7,0,20,0.1,1\n,0.01,20,0.2,2\n"
    rec = read_recording(_write(tmp_path, text))
    np.testing.assert_array_equal(rec.acc_mps2, [1, 2])
    np.testing.assert_array_equal(rec.gyro_radps, [0.1, 0.2])
    assert rec.metadata["phone"] == "test" and rec.disp_m is None


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("t_s,acc_mps2,speed_mps\n0,0,1\n0.01,0,\n", ["missing gyro_radps"]),
        (
            "t_s,acc_mps2,gyro_radps,speed_mps\n0,0,0,1\n0.01,nan,0,\n",
            ["acc_mps2 must be finite", "line 3", "allow_missing"],
        ),
        ("t_s,acc_mps2,gyro_radps,speed_mps\n0,0,0,1\n0.01,,0,\n", ["acc_mps2", "line 3"]),
        (
            "t_s,acc_mps2,gyro_radps,speed_mps\n0,0,0,1\n0.01,abc,0,\n",
            ["line 3, column acc_mps2: expected a number, got 'abc'"],
        ),
        (
            "t_s,acc_mps2,gyro_radps,speed_mps\n0,0,0,1\n0.02,0,0,\n0.01,0,0,\n",
            ["strictly increasing", "0.01 s at line 4 after 0.02 s at line 3"],
        ),
        (
            "t_s,acc_mps2,gyro_radps,speed_mps\n0,0,0,1\n0.01,0,0,\n0.01,0,0,\n",
            ["duplicated time stamp 0.01 s at line 3 and line 4"],
        ),
        ("t_s,acc_mps2,gyro_radps,speed_mps\n0,0,0,\n0.01,0,0,\n", ["at least one GPS fix"]),
        ("t_s,acc_mps2,gyro_radps,speed_mps\n0,0,0,1\n", ["at least 2 rows"]),
        ("t_s,acc_mps2,gyro_radps,speed_mps\n0,0,0,1\n0.01,0,0\n", ["line 3", "expected 4"]),
        ("# only a comment\n", ["no header line"]),
        ("t_s,acc_mps2,gyro_radps,speed_mps\n0,0,0,-1\n0.01,0,0,\n", ["non-negative"]),
        ("t_s,acc_mps2,gyro_radps,speed_mps\n,0,0,1\n0.01,0,0,\n", ["t_s must be finite"]),
    ],
)
def test_bad_files_give_one_clear_line(tmp_path, text, words):
    path = _write(tmp_path, text)
    with pytest.raises(InputError) as info:
        read_recording(path)
    message = str(info.value)
    assert "\n" not in message and str(path) in message
    for word in words:
        assert word in message


def test_allow_missing_keeps_nan_samples(tmp_path):
    text = "t_s,acc_mps2,gyro_radps,speed_mps\n0,0,0,1\n0.01,,0,\n0.02,1,nan,\n"
    rec = read_recording(_write(tmp_path, text), allow_missing=True)
    assert rec.allow_missing and rec.n_missing == 2
    assert np.isnan(rec.acc_mps2[1]) and np.isnan(rec.gyro_radps[2])
    with pytest.raises(InputError, match="t_s must be finite"):
        read_recording(
            _write(tmp_path, "t_s,acc_mps2,gyro_radps,speed_mps\n0,0,0,1\n,0,0,\n"),
            allow_missing=True,
        )


def test_constructor_validates_and_freezes():
    with pytest.raises(InputError, match="speed_mps must have 2 samples"):
        Recording([0, 1], [0, 0], [0, 0], [1.0])
    with pytest.raises(InputError, match="metadata keys must be identifiers"):
        Recording([0, 1], [0, 0], [0, 0], [1, 1], metadata={"bad key": "x"})
    with pytest.raises(InputError, match="must be one line"):
        Recording([0, 1], [0, 0], [0, 0], [1, 1], metadata={"k": "a\nb"})
    with pytest.raises(InputError, match="gyro_radps must be finite"):
        Recording([0, 1], [0, 0], [0, np.inf], [1, 1], allow_missing=True)
    rec = _recording()
    with pytest.raises(ValueError, match="read-only"):
        rec.acc_mps2[0] = 1.0
    with pytest.raises(TypeError):
        rec.metadata["x"] = "y"


def test_failed_write_leaves_existing_file_and_no_temporary(tmp_path, monkeypatch):
    path = tmp_path / "drive.csv"
    path.write_text("good data\n")
    with pytest.raises(InputError, match="must be a Recording"):
        write_recording(path, {"t_s": [0, 1]})
    import hcobs.recordings.recording as module

    # A failure in the middle of the streamed rows (here: after the first block was
    # written): atomic_write removes the temporary file and leaves the destination alone.
    def failing_rows(columns, digits):
        yield "0,0,0,1\n"
        raise RuntimeError("disk full")

    monkeypatch.setattr(module, "number_rows", failing_rows)
    with pytest.raises(RuntimeError, match="disk full"):
        write_recording(path, _recording())
    assert path.read_text() == "good data\n"
    assert os.listdir(tmp_path) == ["drive.csv"]


def test_speed_profile_closed_forms_and_errors(tmp_path):
    # Closed form: v = 5 + t to 10 s, then 15 m/s: s = 5 t + t^2 / 2, then 100 + 15 (t - 10).
    sp = SpeedProfile([0.0, 10.0], [5.0, 15.0])
    t = np.array([0.0, 2.0, 10.0, 14.0])
    expected = [0.0, 12.0, 100.0, 160.0]
    np.testing.assert_allclose(sp.distance_at(t), expected, rtol=1e-15)
    for time, dist in zip(t, expected):
        assert sp.time_at_distance(dist) == pytest.approx(time, rel=1e-13, abs=1e-13)
    path = _write(tmp_path, "# slowing down\nt_s,speed_kmh\n0,36\n5,18\n", "speed.csv")
    read = read_speed_profile(path)
    np.testing.assert_allclose(read.speed_mps, [10.0, 5.0])
    assert read.time_at_distance(37.5) == pytest.approx(5.0)  # (10 + 5) / 2 * 5 s
    with pytest.raises(InputError, match="must start at time_s = 0"):
        SpeedProfile([1.0, 2.0], [1.0, 1.0])
    with pytest.raises(InputError, match="speed_mps must be positive"):
        SpeedProfile([0.0, 2.0], [1.0, 0.0])
    with pytest.raises(InputError, match="time_s must be strictly increasing"):
        SpeedProfile([0.0, 0.0], [1.0, 1.0])
    with pytest.raises(InputError, match="missing speed_mps"):
        read_speed_profile(_write(tmp_path, "t_s,v\n0,1\n", "bad.csv"))
    with pytest.raises(InputError, match="line 3, column speed_kmh"):
        read_speed_profile(_write(tmp_path, "t_s,speed_kmh\n0,10\n1,\n", "bad2.csv"))


def _spread_values(n, seed):
    """Numbers over many magnitudes and signs, with round decimals and exact zeros among them."""
    rng = np.random.default_rng(seed)
    values = rng.standard_normal(n) * 10.0 ** rng.integers(-12, 12, n)
    values[::7] = np.round(values[::7], 3)
    values[::11] = 0.0
    return values


def test_written_text_is_printf_10g_per_value_and_empty_for_nan(tmp_path):
    # Reference: Python's format() of each value on its own (the C printf %g rules the
    # format documents), and numpy's savetxt of the same rows with "nan" cleared.
    n = 3000
    acc, gyro = _spread_values(n, 1), _spread_values(n, 2)
    speed = np.full(n, np.nan)
    speed[::50] = np.abs(_spread_values(n, 3)[::50])
    rec = Recording(np.arange(n) * 0.005, acc, gyro, speed)
    path = tmp_path / "drive.csv"
    write_recording(path, rec)
    rows = path.read_text().splitlines()[3:]
    expected = [
        ",".join("" if np.isnan(v) else f"{v:.10g}" for v in row)
        for row in zip(rec.t_s.tolist(), acc.tolist(), gyro.tolist(), speed.tolist())
    ]
    assert rows == expected
    buffer = io.StringIO()
    np.savetxt(buffer, np.column_stack([rec.t_s, acc, gyro, speed]), fmt="%.10g", delimiter=",")
    assert rows == buffer.getvalue().replace("nan", "").splitlines()


def test_round_trip_is_exact_to_the_written_digits(tmp_path):
    # Reference: float() of each value's 10-digit text is what a reader must give back.
    n = 2000
    lat = np.full(n, np.nan)
    lon = np.full(n, np.nan)
    lat[::20], lon[::20] = 48.123456789123, -11.98765432198
    speed = np.full(n, np.nan)
    speed[::20] = 8.123456789123
    rec = Recording(
        np.arange(n) / 200.0 + 1e3 / 3,
        _spread_values(n, 4),
        _spread_values(n, 5),
        speed,
        disp_m=_spread_values(n, 6),
        angle_rad=_spread_values(n, 7),
        latitude_deg=lat,
        longitude_deg=lon,
    )
    path = tmp_path / "drive.csv"
    write_recording(path, rec)
    back = read_recording(path)
    for name in (*RECORDING_COLUMNS, "disp_m", "angle_rad", "latitude_deg", "longitude_deg"):
        written = np.array(
            [np.nan if np.isnan(v) else float(f"{v:.10g}") for v in getattr(rec, name).tolist()]
        )
        np.testing.assert_array_equal(getattr(back, name), written, err_msg=name)


def test_write_streams_blocks_and_gives_format_recordings_text(tmp_path, monkeypatch):
    import hcobs._files as files
    import hcobs.recordings.recording as module

    monkeypatch.setattr(files, "CHUNK_ROWS", 100)
    pieces = []

    def counting_write(path, chunks):
        files.write_text_atomic(path, "".join(pieces.append(c) or c for c in chunks))

    monkeypatch.setattr(module, "write_chunks_atomic", counting_write)
    rec = _recording()
    path = tmp_path / "drive.csv"
    write_recording(path, rec)
    assert len(pieces) == 1 + 6  # the head, then 501 rows in blocks of 100
    assert max(len(p.splitlines()) for p in pieces[1:]) == 100
    assert path.read_text() == module.format_recording(rec)


# Layouts the numpy block reader hands to the line-by-line reader; both must agree.
_ODD_LAYOUTS = [
    "# c\nt_s,acc_mps2,gyro_radps,speed_mps\n0,1,2,3\n\n0.01,1,2,\n# note\n0.02, 1 ,2,  \n",
    "t_s,acc_mps2,gyro_radps,speed_mps\r\n0,1,2,3\r\n0.01,1_0,2,\r\n",
    "t_s , acc_mps2,gyro_radps,speed_mps\n0,1,2,3\n0.01,1,2,\t\n0.02,1,2, \n",
    "t_s,acc_mps2,gyro_radps,speed_mps\n0,1,2,3\x0c0.01,1,2,\n0.02,1,2,\n",
]


@pytest.mark.parametrize("text", _ODD_LAYOUTS)
def test_odd_but_valid_layouts_read_as_the_line_reader_reads_them(tmp_path, text):
    import hcobs.recordings.recording as module

    path = _write(tmp_path, text)
    metadata, columns, lines = module._read_table(path, RECORDING_COLUMNS)
    by_line = module._read_table_by_line(text.replace("\r\n", "\n"), path, RECORDING_COLUMNS, ())
    assert metadata == by_line[0]
    np.testing.assert_array_equal(lines, by_line[2])
    for name in RECORDING_COLUMNS:
        np.testing.assert_array_equal(columns[name], by_line[1][name])
    assert read_recording(path).n_samples == len(lines)


def test_plain_file_of_many_blocks_names_the_bad_line(tmp_path, monkeypatch):
    import hcobs._plain_table as plain

    # Rows past the first numpy block: the line number must count the rows of every block.
    monkeypatch.setattr(plain, "_BLOCK_CHARS", 4096)
    n = 5000
    rec = Recording(np.arange(n) * 0.005, np.sin(np.arange(n)), np.zeros(n), np.full(n, 8.0))
    path = tmp_path / "drive.csv"
    write_recording(path, rec)
    lines = path.read_text().splitlines()
    assert sum(len(x) + 1 for x in lines) > 20 * 4096
    np.testing.assert_array_equal(
        read_recording(path).acc_mps2, [float(x.split(",")[1]) for x in lines[3:]]
    )
    bad = 3 + 4000  # a 0-based index into lines: file line bad + 1
    lines[bad] = lines[bad].replace(",0,", ",zero,", 1)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError) as info:
        read_recording(path)
    assert f"line {bad + 1}, column gyro_radps: expected a number, got 'zero'" in str(info.value)
    lines[bad] = lines[bad].replace("zero", "0")
    lines[bad + 5], lines[bad + 6] = lines[bad + 6], lines[bad + 5]
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=f"at line {bad + 7} after .* at line {bad + 6}"):
        read_recording(path)


def test_a_written_file_is_read_by_numpy_blocks_not_line_by_line(tmp_path, monkeypatch):
    import hcobs.recordings.recording as module

    path = tmp_path / "drive.csv"
    write_recording(
        path, _recording(latitude_deg=np.full(501, 48.0), longitude_deg=np.full(501, 11.0))
    )

    def refuse(*args):
        raise AssertionError("the line-by-line reader was used for a plain file")

    monkeypatch.setattr(module, "_read_table_by_line", refuse)
    assert read_recording(path).has_positions
    with pytest.raises(AssertionError, match="line-by-line"):
        read_recording(_write(tmp_path, "t_s,acc_mps2,gyro_radps,speed_mps\n0,0,0,1\n\n1,0,0,1\n"))
