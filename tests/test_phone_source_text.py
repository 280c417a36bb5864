"""Tests of hcobs.phone.source (zip / folder / file) and hcobs.phone.text (text tables).

Reference values: tables and archives written by hand here in the dialects the apps
document (phyphox's five CSV variants with quoted headers and the ``'`` guard, as in
its ``DataExport.java``; AndroSensor's ``;`` + cp1252 with trailing spaces in names;
Sensor Logger's ``time,seconds_elapsed,z,y,x``), the values parsed compared with
Python's own :class:`float` of the same text, and byte counts of the inputs.
"""

from __future__ import annotations

import os
import time
import zipfile

import numpy as np
import pytest

from hcobs.phone.source import ExportSource, open_source
from hcobs.phone.text import Table, decode_text, read_member_table, read_table
from tests._errors import one_line_error

# ------------------------------------------------------------------ source


def _zip(path, members: dict[str, bytes | str]):
    with zipfile.ZipFile(path, "w") as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    return path


def test_zip_members_ignore_macos_forks_and_dotfiles(tmp_path):
    path = _zip(
        tmp_path / "e.zip",
        {
            "Accelerometer.csv": "a",
            "meta/device.csv": "b",
            "__MACOSX/._Accelerometer.csv": "x",
            ".DS_Store": "y",
            "meta/.hidden": "z",
        },
    )
    source = open_source(path)
    assert isinstance(source, ExportSource)
    assert source.kind == "zip"
    assert source.path == str(path)
    assert source.members() == ("Accelerometer.csv", "meta/device.csv")
    assert source.read("meta/device.csv") == b"b"
    assert source.find("DEVICE.CSV") == "meta/device.csv"
    assert source.find("nothing.csv", "accelerometer.csv") == "Accelerometer.csv"
    assert source.find("nothing.csv") is None
    assert source.label("meta/device.csv") == f"{path}/meta/device.csv"


def test_zip_with_one_top_folder_is_named_as_the_app_wrote_it(tmp_path):
    path = _zip(tmp_path / "e.zip", {"walk/Gyroscope.csv": "g", "walk/meta/time.csv": "t"})
    source = open_source(path)
    assert source.members() == ("Gyroscope.csv", "meta/time.csv")
    assert source.read("Gyroscope.csv") == b"g"


def test_find_prefers_the_shallowest_member(tmp_path):
    path = _zip(tmp_path / "e.zip", {"old/Location.csv": "old", "Location.csv": "new"})
    source = open_source(path)
    assert source.read(source.find("location.csv")) == b"new"


def test_zip_is_recognised_by_content_not_extension(tmp_path):
    path = _zip(tmp_path / "export.dat", {"a.csv": "1"})
    assert open_source(path).kind == "zip"
    not_zip = tmp_path / "fake.zip"
    not_zip.write_text("t,x\n1,2\n")
    source = open_source(not_zip)
    assert source.kind == "file"
    assert source.members() == ("fake.zip",)
    assert source.read("fake.zip") == b"t,x\n1,2\n"
    assert source.label("fake.zip") == str(not_zip)


def test_folder_members_are_relative_posix_names(tmp_path):
    (tmp_path / "export" / "meta").mkdir(parents=True)
    (tmp_path / "export" / "Location.csv").write_text("l")
    (tmp_path / "export" / "meta" / "device.csv").write_text("d")
    (tmp_path / "export" / ".git").mkdir()
    (tmp_path / "export" / ".git" / "HEAD").write_text("ref")
    source = open_source(tmp_path / "export")
    assert source.kind == "folder"
    assert source.members() == ("Location.csv", "meta/device.csv")
    assert source.read("meta/device.csv") == b"d"


def test_folder_with_one_subfolder_is_stripped(tmp_path):
    (tmp_path / "x" / "2023-03-17").mkdir(parents=True)
    (tmp_path / "x" / "2023-03-17" / "Metadata.csv").write_text("m")
    assert open_source(tmp_path / "x").members() == ("Metadata.csv",)


def test_truncated_zip_is_one_line(tmp_path):
    path = _zip(tmp_path / "e.zip", {"a.csv": "t,x\n" + "1,2\n" * 1000})
    data = path.read_bytes()
    cut = tmp_path / "cut.zip"
    cut.write_bytes(data[: len(data) // 2])
    one_line_error(lambda: open_source(cut), str(cut), "truncated or broken zip")


def test_empty_inputs_are_one_line(tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / ".DS_Store").write_text("x")
    one_line_error(lambda: open_source(empty), "empty folder")
    one_line_error(lambda: open_source(_zip(tmp_path / "z.zip", {})), "empty zip")
    macos = _zip(tmp_path / "m.zip", {"__MACOSX/._a.csv": "x"})
    one_line_error(lambda: open_source(macos), "empty zip")
    one_line_error(lambda: open_source(tmp_path / "absent.csv"), "no such file or folder")


def test_reading_an_absent_member_names_the_members(tmp_path):
    source = open_source(_zip(tmp_path / "e.zip", {"a.csv": "1"}))
    one_line_error(lambda: source.read("b.csv"), "no member 'b.csv'", "a.csv")


def test_a_member_removed_after_opening_is_one_line(tmp_path):
    (tmp_path / "e").mkdir()
    (tmp_path / "e" / "a.csv").write_text("t\n")
    (tmp_path / "e" / "b.csv").write_text("t\n")
    source = open_source(tmp_path / "e")
    (tmp_path / "e" / "a.csv").unlink()
    one_line_error(lambda: source.read("a.csv"), "a.csv: cannot be read")


def test_read_a_prefix(tmp_path):
    source = open_source(_zip(tmp_path / "e.zip", {"a.csv": "0123456789"}))
    assert source.read("a.csv", 4) == b"0123"
    path = tmp_path / "f.csv"
    path.write_text("0123456789")
    assert open_source(path).read("f.csv", 3) == b"012"


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="needs POSIX permissions")
def test_unreadable_file_is_one_line(tmp_path):
    path = tmp_path / "locked.csv"
    path.write_text("t,x\n")
    path.chmod(0)
    try:
        one_line_error(lambda: open_source(path), "cannot be read")
    finally:
        path.chmod(0o644)


# ------------------------------------------------------------------ decoding


def test_decode_utf8_bom_cp1252_and_utf16():
    assert decode_text(b"\xef\xbb\xbft,x\n", "a") == "t,x\n"
    assert decode_text("ACCELEROMETER X (m/s²);°".encode("cp1252"), "a") == (
        "ACCELEROMETER X (m/s²);°"
    )
    assert decode_text("t;m/s²\n".encode("utf-16"), "a") == "t;m/s²\n"
    assert decode_text("°".encode(), "a") == "°"


@pytest.mark.parametrize(
    "data",
    [
        b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR",  # the PNG signature
        b"\xff\xd8\xff\xe0\x00\x10JFIF",  # JPEG
        b"t,x\n1,2\x00\x00\n",  # NUL bytes
        bytes(range(1, 9)) * 10,  # control bytes
        b"SQLite format 3\x00",  # Sensor Logger's other export format
    ],
)
def test_binary_content_is_refused(data):
    one_line_error(lambda: decode_text(data, "f.csv"), "f.csv: not a text table (binary content)")


def test_undecodable_text_names_the_byte():
    # 0x81 is undefined in cp1252 and invalid alone in UTF-8.
    one_line_error(lambda: decode_text(b"t,x\n1,\x81\n", "f.csv"), "0x81", "offset 6")


# ------------------------------------------------------------------ tables


#: phyphox's five CSV variants (DataExport.java): delimiter, decimal separator.
PHYPHOX_VARIANTS = [(",", "."), ("\t", "."), (";", "."), ("\t", ","), (";", ",")]


@pytest.mark.parametrize(("delimiter", "decimal"), PHYPHOX_VARIANTS)
def test_phyphox_variants_are_sniffed(delimiter, decimal):
    names = ['"Time (s)"', '"Acceleration x (m/s^2)"', '"\'-Weird"']
    rows = [["0.000000000E0", "6.421785593E-2", "1.0E0"], ["1.000000000E-2", "NaN", "-2.5E1"]]
    lines = [delimiter.join(names)] + [
        delimiter.join(cell.replace(".", decimal) for cell in row) for row in rows
    ]
    table = read_table("\n".join(lines) + "\n", "p.csv")
    assert (table.delimiter, table.decimal) == (delimiter, decimal)
    assert table.header == ("Time (s)", "Acceleration x (m/s^2)", "-Weird")
    assert table.n_rows == 2
    np.testing.assert_array_equal(table.number("Time (s)"), [0.0, 0.01])
    np.testing.assert_array_equal(
        table.number(table.find("acceleration x")), [0.06421785593, np.nan]
    )
    np.testing.assert_array_equal(table.number("-Weird"), [1.0, -25.0])


def test_androsensor_trailing_spaces_and_crlf():
    text = "Time since start in ms ;ACCELEROMETER X (m/s²) ;\r\n0;9.8;\r\n20;9.7;\r\n"
    table = read_table(text, "a.csv")
    assert table.header == ("Time since start in ms", "ACCELEROMETER X (m/s²)")
    assert table.find("time since start") == "Time since start in ms"
    np.testing.assert_array_equal(table.number("ACCELEROMETER X (m/s²)"), [9.8, 9.7])
    np.testing.assert_array_equal(table.number("time since  start in ms "), [0.0, 20.0])


def test_find_prefers_an_exact_name_then_header_order():
    table = read_table("time,speedAccuracy,speed,Speed2\n1,2,3,4\n", "l.csv")
    assert table.find("speed") == "speed"
    assert table.find("SPEEDACC") == "speedAccuracy"
    assert table.find("absent", "spe") == "speedAccuracy"
    assert table.find("absent", required=False) is None
    one_line_error(lambda: table.find("absent", "gone"), "l.csv", "'absent' or 'gone'", "speed")
    one_line_error(lambda: table.number("gone"), "no column 'gone'")


def test_text_cells_and_quoted_body():
    table = read_table('version,device name,platform\n3,"Pixel, 7",android\n', "m.csv")
    assert table.text("device name") == ["Pixel, 7"]
    assert table.text("platform") == ["android"]


def test_empty_cells_are_nan_and_a_cut_last_line_dropped():
    table = read_table("t,x,y\n0,1,\n1,,2\n2,3", "c.csv")
    assert table.n_rows == 2
    assert table.dropped_rows == 1
    np.testing.assert_array_equal(table.number("x"), [1.0, np.nan])
    np.testing.assert_array_equal(table.number("y"), [np.nan, 2.0])


@pytest.mark.parametrize(
    ("delimiter", "decimal"), [(",", "."), (";", "."), (";", ","), ("\t", "."), ("\t", ",")]
)
@pytest.mark.parametrize("empty", [True, False])
def test_a_plain_table_is_parsed_from_its_bytes_to_the_values_of_float(delimiter, decimal, empty):
    # 17-digit values, epoch nanoseconds, NaN and (or not: one loadtxt of the whole body)
    # empty cells: every dialect's plain table is parsed without splitting cells, to
    # Python's float of each cell's text.
    rng = np.random.default_rng(7)
    values = [repr(float(v)) for v in rng.normal(size=600) * 10.0 ** rng.integers(-5, 5, size=600)]
    values[::97] = ["NaN"] * len(values[::97])
    values[5::89] = [""] * len(values[5::89]) if empty else values[5::89]
    rows = [
        [str(1700000000000000000 + 5000000 * i), *values[3 * i : 3 * i + 3]] for i in range(200)
    ]
    text = "time" + delimiter + delimiter.join("xyz") + "\n"
    text += "\n".join(delimiter.join(r).replace(".", decimal) for r in rows) + "\n"
    table = read_table(text, "p.csv", decimal=decimal)
    for j, name in enumerate(("time", "x", "y", "z")):
        expected = [float(r[j]) if r[j] else np.nan for r in rows]
        np.testing.assert_array_equal(table.number(name), expected)
    assert "_cells" not in vars(table)  # no per-cell strings were made


def test_a_plain_table_hands_out_copies():
    table = read_table("t,x\n0,1\n1,2\n", "c.csv")
    table.number("x")[:] = 0.0
    np.testing.assert_array_equal(table.number("x"), [1.0, 2.0])


def test_header_only_has_no_rows_and_blank_lines_are_skipped():
    assert read_table("t,x\n", "h.csv").n_rows == 0
    table = read_table("\n\nt,x\n1,2\n\n3,4\n", "b.csv")
    np.testing.assert_array_equal(table.number("x"), [2.0, 4.0])


def test_decimal_comma_in_a_decimal_point_file_names_line_and_column():
    text = "t;x\n0.0;1.5\n0.1;2.5\n0.2;9,81\n"
    one_line_error(
        lambda: read_table(text, "d.csv").number("x"),
        "d.csv: line 4, column 'x'",
        "'9,81' has a decimal comma",
    )
    # In a comma-separated file the comma splits the cell: a ragged line, named.
    one_line_error(
        lambda: read_table("\n\nt,x\n0.0,1.5\n0.1,9,81\n0.2,1.0\n", "c.csv"),
        "c.csv: line 5 has 3 cells, the header has 2",
    )


def test_non_numeric_cell_names_line_column_and_cell():
    text = "t,x\n0,1\n1,2\n2,abc\n"
    one_line_error(
        lambda: read_table(text, "n.csv").number("x"),
        "n.csv: line 4, column 'x': expected a number, got 'abc'",
    )


def test_empty_file_is_refused():
    one_line_error(lambda: read_table("", "e.csv"), "e.csv: an empty file")
    one_line_error(lambda: read_table("\n \n", "e.csv"), "e.csv: an empty file")


def test_explicit_dialect_overrides_sniffing():
    table = read_table("a;b\n1,5;2\n", "x.csv", delimiter=";", decimal=",")
    np.testing.assert_array_equal(table.number("a"), [1.5])


def test_trailing_delimiters_on_rows_or_header_only():
    rows_only = read_table("t;x\n0;1;\n1;2;\n", "r.csv")
    np.testing.assert_array_equal(rows_only.number("x"), [1.0, 2.0])
    header_only = read_table("t;x;\n0;1\n1;2\n", "h.csv")
    assert header_only.header == ("t", "x")
    np.testing.assert_array_equal(header_only.number("x"), [1.0, 2.0])


def test_bad_dialect_arguments():
    one_line_error(lambda: read_table("a\n1\n", "x.csv", delimiter="|"), "delimiter must be")
    one_line_error(lambda: read_table("a\n1\n", "x.csv", decimal=";"), "decimal '.' or ','")


def test_values_equal_pythons_float():
    rng = np.random.default_rng(3)
    values = rng.normal(size=500) * 10.0 ** rng.integers(-9, 9, 500)
    cells = [repr(float(v)) for v in values] + [f"{v:.9E}" for v in values]
    table = read_table("x\n" + "\n".join(cells) + "\n", "f.csv")
    assert isinstance(table, Table)
    np.testing.assert_array_equal(table.number("x"), [float(c) for c in cells])


def test_member_table_is_labelled_by_member(tmp_path):
    source = open_source(_zip(tmp_path / "e.zip", {"Gyroscope.csv": "time,z\n1,x\n"}))
    table = read_member_table(source, "Gyroscope.csv")
    one_line_error(lambda: table.number("z"), f"{tmp_path / 'e.zip'}/Gyroscope.csv: line 2")


def test_720000_rows_read_in_seconds():
    """A 1-hour export at 200 Hz: the split and four columns parsed (generous bound).

    The text repeats one block of 1000 distinct Sensor Logger-style rows (17
    significant digits), so that building it costs nothing next to reading it.
    """
    step = np.arange(1000)
    z, y, x = np.sin(step), np.cos(step), step * 1e-7
    block = "".join(
        f"{1679068247354694100 + i * 5_000_000},{i * 0.005!r},{a!r},{b!r},{c!r}\n"
        for i, a, b, c in zip(step.tolist(), z.tolist(), y.tolist(), x.tolist())
    )
    text = "time,seconds_elapsed,z,y,x\n" + block * 720
    start = time.perf_counter()
    table = read_table(text, "big.csv")
    columns = [table.number(name) for name in ("seconds_elapsed", "z", "y", "x")]
    elapsed_s = time.perf_counter() - start
    assert table.n_rows == 720_000
    np.testing.assert_array_equal(columns[1], np.tile(z, 720))
    np.testing.assert_array_equal(columns[3], np.tile(x, 720))
    # Measured 3-7 s on the shared, loaded 2-core machine this was written on; the
    # bound catches a per-value Python loop without flaking under load.
    assert elapsed_s < 30.0
