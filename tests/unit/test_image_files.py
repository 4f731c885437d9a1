"""Photos as files: the format by the name, written in one step, and default names that are safe."""

from __future__ import annotations

import datetime
import os
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from PIL import Image

from asimov_cli.media.frames import VideoFrame
from asimov_cli.media.image_files import (
    ImageFileError,
    image_format,
    photo_file_name,
    safe_robot_name,
    save_frame,
    unused_path,
    write_atomically,
)


def gradient(width: int = 32, height: int = 24) -> VideoFrame:
    y, x = np.mgrid[0:height, 0:width]
    rgb = np.stack([x * 8, y * 10, (x + y) * 4], axis=-1).astype(np.uint8)
    return VideoFrame(width, height, rgb.tobytes(), received_us=1)


@pytest.mark.parametrize(
    ("name", "expected"),
    [("a.png", "PNG"), ("a.PNG", "PNG"), ("a.jpg", "JPEG"), ("b/a.JPEG", "JPEG")],
)
def test_the_extension_chooses_the_format(name: str, expected: str) -> None:
    assert image_format(Path(name)) == expected


@pytest.mark.parametrize(("name", "shown"), [("a.gif", "'.gif'"), ("photo", "no extension")])
def test_other_extensions_are_refused_in_one_line(name: str, shown: str) -> None:
    with pytest.raises(ImageFileError, match=f"must end in .png, .jpg or .jpeg \\(it has {shown}"):
        image_format(Path(name))


def test_a_png_holds_the_frame_pixel_for_pixel(tmp_path: Path) -> None:
    frame = gradient()
    path = tmp_path / "f.png"
    size = save_frame(frame, path)
    assert size == path.stat().st_size
    with Image.open(path) as picture:
        assert (picture.format, picture.mode, picture.size) == ("PNG", "RGB", (32, 24))
        assert np.array_equal(np.asarray(picture), frame.array())


def test_a_jpeg_is_close_to_the_frame(tmp_path: Path) -> None:
    frame = gradient()
    path = tmp_path / "f.jpeg"
    save_frame(frame, path)
    with Image.open(path) as picture:
        assert picture.format == "JPEG" and picture.size == (32, 24)
        error = np.abs(np.asarray(picture).astype(int) - frame.array().astype(int))
    assert error.mean() < 6


def test_nothing_but_the_file_is_left_and_it_has_the_usual_permissions(tmp_path: Path) -> None:
    umask = os.umask(0o022)
    try:
        save_frame(gradient(), tmp_path / "f.png")
    finally:
        os.umask(umask)
    assert os.listdir(tmp_path) == ["f.png"]
    assert (tmp_path / "f.png").stat().st_mode & 0o777 == 0o644


def test_an_existing_file_is_kept_unless_overwrite(tmp_path: Path) -> None:
    path = tmp_path / "f.png"
    path.write_bytes(b"precious")
    with pytest.raises(FileExistsError):
        write_atomically(path, b"new")
    assert path.read_bytes() == b"precious"
    assert os.listdir(tmp_path) == ["f.png"]  # the temporary file is gone too
    write_atomically(path, b"new", overwrite=True)
    assert path.read_bytes() == b"new"


def test_an_unwritable_place_is_an_os_error_and_leaves_nothing(tmp_path: Path) -> None:
    with pytest.raises(OSError):
        save_frame(gradient(), tmp_path / "missing" / "f.png")
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize(
    ("name", "safe"),
    [
        ("lab", "lab"),
        ("sdk-3-my.robot_1", "sdk-3-my.robot_1"),
        ("robot/../../etc", "robot-..-..-etc"),
        ("..", "robot"),
        ("-rf", "rf"),
        ("a b\x1b[31m", "a-b-31m"),
        ("名前", "robot"),
        ("", "robot"),
        (None, "robot"),
        ("x" * 100, "x" * 48),
    ],
)
def test_a_robot_name_is_made_safe_for_a_file_name(name: str | None, safe: str) -> None:
    assert safe_robot_name(name) == safe


@given(st.text())
def test_a_safe_name_is_never_empty_hidden_or_a_path(name: str) -> None:
    safe = safe_robot_name(name)
    assert re.fullmatch(r"[A-Za-z0-9_][A-Za-z0-9._-]{0,47}", safe)
    assert safe not in (".", "..") and "/" not in safe


def test_a_default_name_holds_the_robot_and_the_time() -> None:
    when = datetime.datetime(2025, 3, 4, 5, 6, 7)
    assert photo_file_name("lab/1", when) == "lab-1-20250304-050607.png"
    assert photo_file_name(None, when, ".jpg") == "robot-20250304-050607.jpg"


def test_a_taken_name_gets_a_number(tmp_path: Path) -> None:
    assert unused_path(tmp_path, "a.png") == tmp_path / "a.png"
    (tmp_path / "a.png").touch()
    (tmp_path / "a-2.png").touch()
    assert unused_path(tmp_path, "a.png") == tmp_path / "a-3.png"
