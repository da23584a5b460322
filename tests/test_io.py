"""Numbers written as expressions of pi, joint-position parsing, tables, atomic writes."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pytest

from robojac._io import (
    atomic_write_text,
    dumps_json,
    format_number,
    format_table,
    format_vector,
    parse_joint_values,
    parse_number,
    parse_vector,
)
from robojac.exceptions import InvalidArgument


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("pi", math.pi),
        ("pi/3", math.pi / 3),
        ("-pi/2", -math.pi / 2),
        ("2*pi/3", 2 * math.pi / 3),
        ("1e-3", 1e-3),
        (" 0.5 ", 0.5),
        ("deg(90)", math.pi / 2),
        ("sqrt(2)/2", math.sqrt(2) / 2),
        ("-(pi - 1)", 1 - math.pi),
    ],
)
def test_parse_number(text, value):
    assert parse_number(text) == pytest.approx(value, abs=1e-15)


@pytest.mark.parametrize("text", ["", "pie", "__import__('os')", "1/0", "pi pi", "x"])
def test_parse_number_rejects(text):
    with pytest.raises(InvalidArgument):
        parse_number(text)


def test_parse_vector_checks_length():
    np.testing.assert_allclose(parse_vector("0.5,3.0,pi"), [0.5, 3.0, math.pi])
    with pytest.raises(InvalidArgument, match="expected 3 numbers, got 2"):
        parse_vector("1,2", length=3)
    with pytest.raises(InvalidArgument, match="empty entry"):
        parse_vector("1,,2")


def test_parse_joint_values_positional_and_named():
    assert parse_joint_values("0, pi/2, 0") == [0, math.pi / 2, 0]
    assert parse_joint_values("j1=0.1, j3=pi") == {"j1": 0.1, "j3": math.pi}
    with pytest.raises(InvalidArgument, match="mix"):
        parse_joint_values("0.1, j2=3")
    with pytest.raises(InvalidArgument, match="twice"):
        parse_joint_values("j1=1, j1=2")


def test_json_handles_numpy_and_non_finite():
    text = dumps_json({"a": np.arange(3), "b": np.float64(np.inf), "c": np.nan, "d": (1, 2)})
    assert '"a": [\n    0,' in text
    assert "null" in text and "Infinity" not in text and "NaN" not in text


def test_format_table_aligns_columns():
    text = format_table([("j1", 1.0), ("joint_two", -0.25)], ["joint", "value"])
    lines = text.splitlines()
    assert lines[0].startswith("joint")
    assert lines[2].endswith("1.0000") and lines[3].endswith("-0.2500")
    assert len({len(line) for line in lines[2:]}) == 1


def test_format_vector_matches_format_number():
    q = np.array([0.1, -0.0, -1e-9, 2e7, -math.pi / 2, 0.0])
    assert format_vector(q) == "(0.1000, 0.0000, -1.000e-09, 2.000e+07, -1.5708, 0.0000)"
    assert format_vector(q) == "(" + ", ".join(format_number(float(v), 4) for v in q) + ")"
    assert format_vector([1.23456, -0.00001], 3) == "(1.235, -1.00e-05)"
    assert format_vector([]) == "()"


def test_atomic_write_leaves_old_file_on_failure(tmp_path, monkeypatch):
    target = tmp_path / "out.json"
    target.write_text("old")

    def boom(*args):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError):
        atomic_write_text(target, "new")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]  # no temporary left behind


def test_atomic_write_gives_ordinary_permissions(tmp_path):
    old = os.umask(0o022)
    try:
        atomic_write_text(tmp_path / "new.txt", "x")
    finally:
        os.umask(old)
    assert (tmp_path / "new.txt").stat().st_mode & 0o777 == 0o644
    existing = tmp_path / "script.sh"
    existing.write_text("old")
    existing.chmod(0o755)
    atomic_write_text(existing, "new")
    assert existing.stat().st_mode & 0o777 == 0o755 and existing.read_text() == "new"


def test_json_non_finite_is_null():
    assert dumps_json([np.inf, -np.inf, np.nan, 1.5]).split() == [
        "[",
        "null,",
        "null,",
        "null,",
        "1.5",
        "]",
    ]


def test_atomic_write_refuses_folders_and_devices(tmp_path):
    with pytest.raises(IsADirectoryError) as info:
        atomic_write_text(tmp_path, "x")
    assert info.value.filename == str(tmp_path)
    with pytest.raises(OSError, match="not a regular file"):
        atomic_write_text("/dev/null", "x")
    assert Path("/dev/null").is_char_device()


# --------------------------------------------------------------------------------------------
# zero to rounding (issue 12, item 9)


def test_zero_to_rounding_is_relative_to_the_scale():
    from robojac._io import ZERO_RTOL, zero_to_rounding

    c = math.cos(math.pi / 2)  # 6.123e-17, not 0
    assert c != 0 and zero_to_rounding(c, 1.0) == 0.0
    assert zero_to_rounding(c, 1e-16) == c  # next to numbers of its own size it is a value
    assert zero_to_rounding(-7.6e-19, 1.83) == 0.0
    assert zero_to_rounding(1e-11, 1.0) == 1e-11  # a rounded pi/2 in a URDF is a real value
    assert zero_to_rounding(ZERO_RTOL * 2.0, 2.0) == 0.0
    assert zero_to_rounding(ZERO_RTOL * 2.0 * (1 + 1e-9), 2.0) != 0.0
    assert zero_to_rounding(c, None) == c and zero_to_rounding(math.inf, 1.0) == math.inf
    assert zero_to_rounding(c, math.nan) == c


def test_format_number_table_and_vector_with_scales():
    from robojac._io import format_table

    c = math.cos(math.pi / 2)
    assert format_number(c) == "6.123e-17"  # no scale: the raw number
    assert format_number(c, scale=1.0) == "0.0000"
    assert format_number(-c, 6, scale=1.0) == "0.000000"
    assert format_vector([c, 1.0, -2.776e-20], scale=1.0) == "(0.0000, 1.0000, 0.0000)"
    table = format_table([("a", c, c), ("b", 1.0, 2e-17)], ["", "x", "y"], scales=[None, 1.0, None])
    assert "6.123e-17" not in table.splitlines()[2].split()[1]
    assert table.splitlines()[2].split() == ["a", "0.0000", "6.123e-17"]
    assert table.splitlines()[3].split() == ["b", "1.0000", "2.000e-17"]
    assert format_table([(c, 3.0)], scales=3.0).split() == ["0.0000", "3.0000"]
