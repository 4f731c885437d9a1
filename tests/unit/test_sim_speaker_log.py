"""The simulator's speaker log: per client track, how long, how much sound, at what pitch."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest

from asimov_cli.media.frames import AudioChunk
from asimov_cli.sim.speaker_log import HeardTrack, SpeakerLog

TRACK = "operator/asimov-speaker"


def tone(hz: float, rate: int, seconds: float, channels: int = 1, level: float = 0.3) -> bytes:
    t = np.arange(round(rate * seconds)) / rate
    mono = np.round(level * 32767 * np.sin(2 * np.pi * hz * t)).astype("<i2")
    return np.repeat(mono[:, None], channels, axis=1).tobytes()


def chunks(pcm: bytes, rate: int, channels: int, track: str = TRACK) -> list[AudioChunk]:
    size = rate // 50 * 2 * channels  # 20 ms
    return [
        AudioChunk(rate, channels, pcm[i : i + size], 1_000 + i, track)
        for i in range(0, len(pcm), size)
    ]


def clock() -> int:
    return 9_999


def test_a_tone_then_silence_is_logged_as_one_json_line_when_the_track_ends() -> None:
    records: list[HeardTrack] = []
    sink = io.StringIO()
    log = SpeakerLog(records, sink, clock)
    audio = tone(880.0, 48000, 1.0) + bytes(2 * 48000 // 2)  # 1 s of 880 Hz, 0.5 s silence
    for chunk in chunks(audio, 48000, 1):
        log.on_chunk(chunk)
    assert sink.getvalue() == ""  # nothing until the track ends
    log.on_end(TRACK)
    line = json.loads(sink.getvalue())
    assert line == {
        "track": TRACK,
        "duration_s": 1.5,
        "sound_s": 1.0,
        "dominant_hz": pytest.approx(880.0, abs=0.2),
        "sample_rate": 48000,
        "channels": 1,
        "started_us": 1_000,
        "ended_us": 9_999,
    }
    assert sink.getvalue().count("\n") == 1
    assert [r.as_record() for r in records] == [line]


def test_stereo_tracks_are_kept_apart_and_a_silent_one_has_no_frequency() -> None:
    records: list[HeardTrack] = []
    log = SpeakerLog(records, None, clock)
    loud, quiet = "a/speaker", "b/speaker"
    for a, b in zip(
        chunks(tone(523.25, 16000, 0.4, channels=2), 16000, 2, loud),
        chunks(bytes(4 * 16000 * 4 // 10), 16000, 2, quiet),
        strict=True,
    ):
        log.on_chunk(a)
        log.on_chunk(b)
    log.on_end(quiet)
    log.on_end(loud)
    log.on_end("never/seen")  # a track that sent nothing leaves no record
    assert [(r.track, r.channels, r.sound_s, r.dominant_hz) for r in records] == [
        (quiet, 2, 0.0, None),
        (loud, 2, pytest.approx(0.4), pytest.approx(523.25, abs=0.5)),
    ]


def test_closing_ends_the_tracks_still_open() -> None:
    records: list[HeardTrack] = []
    log = SpeakerLog(records, None, clock)
    for chunk in chunks(tone(440.0, 16000, 0.2), 16000, 1):
        log.on_chunk(chunk)
    log.close()
    assert [(r.track, r.duration_s) for r in records] == [(TRACK, pytest.approx(0.2))]


def test_a_clients_track_name_is_kept_as_its_string_and_escaped_in_json() -> None:
    sink = io.StringIO()
    log = SpeakerLog([], sink, clock)
    name = 'evil\x1b[2J"\n/track'
    for chunk in chunks(tone(440.0, 16000, 0.1), 16000, 1, name):
        log.on_chunk(chunk)
    log.on_end(name)
    text = sink.getvalue()
    assert "\x1b" not in text and text.count("\n") == 1
    assert json.loads(text)["track"] == name
