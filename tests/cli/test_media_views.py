"""The text the media verbs show: progress, results, and names from the robot kept inert."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from asimov_cli.commands.listen_view import (
    Listened,
    clock,
    describe_format,
    listened_line,
    progress_text,
)
from asimov_cli.commands.photo_view import PhotoTaken, photo_line, photo_record
from asimov_cli.commands.play_sound_view import Played, played_line
from asimov_cli.media.frames import VideoFrame
from asimov_cli.media.wav import WavInfo


@pytest.mark.parametrize(
    ("seconds", "shown"),
    [
        (0.0, "00:00.0"),
        (3.27, "00:03.2"),
        (59.96, "00:59.9"),
        (61.25, "01:01.2"),
        (6000, "100:00.0"),
    ],
)
def test_the_clock_is_minutes_seconds_and_tenths_rounded_down(seconds: float, shown: str) -> None:
    assert clock(seconds) == shown


def test_the_progress_line_shows_the_time_against_the_duration_and_the_level() -> None:
    assert progress_text(3.2, 10.0, -31.4) == "00:03.2 / 00:10.0   -31 dBFS"
    assert progress_text(3.2, None, -math.inf) == "00:03.2  -inf dBFS"


def test_formats_are_named_as_people_say_them() -> None:
    assert describe_format(16000, 1) == "16000 Hz mono"
    assert describe_format(48000, 2) == "48000 Hz stereo"
    assert describe_format(44100, 6) == "44100 Hz 6 channels"


def test_names_from_the_robot_are_escaped_in_the_lines() -> None:
    frame = VideoFrame(2, 1, bytes(6), received_us=5, track="cam\x1b[2J", sequence=3)
    taken = PhotoTaken(Path("a.png"), 1234, frame, 12.4, "sim\x07")
    assert photo_line(taken) == (
        'saved a.png: 2x1, 1,234 bytes; the frame was 12 ms old (camera "cam\\x1b[2J")'
    )
    assert photo_record(taken)["camera"] == "cam\x1b[2J"  # JSON escapes it itself
    listened = Listened(Path("h.wav"), 16000, 1, 8000, 16044, "mic\r", "signal")
    assert listened_line(listened) == (
        'recorded 0.5 s of 16000 Hz mono to h.wav (16,044 bytes; microphone "mic\\x0d")'
    )


def test_a_silenced_sound_says_how_much_went_out() -> None:
    info = WavInfo(16000, 2, 16, 160000, 44)
    assert played_line(Played(Path("t.wav"), info, 2.34, "signal")) == (
        "silenced t.wav (10.0 s, 16000 Hz stereo) after 2.3 s"
    )


def test_a_recorded_frame_says_when_it_was_recorded_not_its_age() -> None:
    import datetime

    when = datetime.datetime(2026, 1, 2, 3, 4, 5)
    frame = VideoFrame(2, 1, bytes(6), received_us=int(when.timestamp() * 1e6), track="camera")
    taken = PhotoTaken(Path("a.png"), 10, frame, None, "lab")
    assert photo_line(taken) == (
        "saved a.png: 2x1, 10 bytes; the frame was recorded at 2026-01-02 03:04:05 "
        '(camera "camera")'
    )
    assert photo_record(taken)["age_ms"] is None
