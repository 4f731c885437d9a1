"""A network link's camera and microphone readers: fan-out, newest-wins, track choice, PCM."""

from __future__ import annotations

import asyncio

import pytest

from asimov_cli.media.frames import AudioChunk, VideoFrame
from asimov_cli.session.errors import UsageError
from asimov_cli.transports.media_fanout import Changes, Feed, PcmFramer, wait_for_track


def pixels(value: int, width: int = 4, height: int = 2) -> bytes:
    return bytes([value]) * (width * height * 3)


async def turns(n: int = 3) -> None:
    for _ in range(n):
        await asyncio.sleep(0)


async def test_a_slow_reader_gets_the_newest_frame_and_each_reader_its_own() -> None:
    emptied: list[Feed] = []
    feed = Feed("camera", emptied.append)
    slow: list[VideoFrame] = []
    fast: list[VideoFrame] = []
    first = feed.add_frame_reader(slow.append)
    feed.add_frame_reader(fast.append)
    for value in (1, 2, 3):
        feed.frame(4, 2, pixels(value), value)  # three frames within one loop turn
    assert slow == [] and fast == []  # never inline: on a later turn
    await turns()
    assert [f.rgb[0] for f in slow] == [3] and [f.rgb[0] for f in fast] == [3]
    assert (slow[0].sequence, slow[0].track, slow[0].received_us) == (3, "camera", 3)
    await first.close()
    await first.close()  # twice is fine
    feed.frame(4, 2, pixels(4), 4)
    await turns()
    assert len(slow) == 1 and [f.sequence for f in fast] == [3, 4]
    assert emptied == []


async def test_the_last_reader_leaving_empties_the_feed_and_a_closed_reader_gets_nothing() -> None:
    emptied: list[Feed] = []
    feed = Feed("camera", emptied.append)
    got: list[VideoFrame] = []
    reader = feed.add_frame_reader(got.append)
    feed.frame(4, 2, pixels(1), 1)
    await reader.close()  # before the pending frame was delivered
    await turns()
    assert got == [] and emptied == [feed] and feed.readers == 0


async def test_a_failing_reader_does_not_stop_the_others(caplog: pytest.LogCaptureFixture) -> None:
    feed = Feed("camera", lambda _: None)

    def broken(frame: VideoFrame) -> None:
        raise RuntimeError("bug")

    got: list[VideoFrame] = []
    feed.add_frame_reader(broken)
    feed.add_frame_reader(got.append)
    feed.frame(4, 2, pixels(1), 1)
    await turns()
    assert len(got) == 1
    assert "a camera reader failed" in caplog.text


async def test_audio_readers_get_every_chunk_in_order() -> None:
    emptied: list[Feed] = []
    feed = Feed("microphone", emptied.append)
    one: list[AudioChunk] = []
    two: list[AudioChunk] = []
    first = feed.add_chunk_reader(one.append)
    feed.add_chunk_reader(two.append)
    chunks = [AudioChunk(48000, 1, bytes([n, 0]) * 480, n, "microphone") for n in range(5)]
    for chunk in chunks:
        feed.chunk(chunk)
    assert one == chunks and two == chunks
    await first.close()
    feed.chunk(chunks[0])
    assert len(one) == 5 and len(two) == 6 and emptied == []


async def test_the_first_track_is_taken_when_none_is_named_and_a_later_one_is_waited_for() -> None:
    names: list[str] = []
    changes = Changes()
    waiting = asyncio.ensure_future(wait_for_track(lambda: names, None, changes, 5.0))
    await turns()
    assert not waiting.done()
    names.extend(["front", "rear"])
    changes.changed()
    assert await waiting == "front"
    named = asyncio.ensure_future(wait_for_track(lambda: names, "side", changes, 5.0, grace=5.0))
    await turns()
    names.append("side")
    changes.changed()
    assert await named == "side"


async def test_a_wrong_name_lists_the_robots_cameras_once_the_grace_is_over() -> None:
    names = ["front", "rear\x1b[2J"]
    with pytest.raises(UsageError) as error:
        await wait_for_track(lambda: names, "side", Changes(), 5.0, robot="r1", grace=0.01)
    assert str(error.value) == (
        "robot r1 has no camera named 'side'; its cameras: front, rear\\x1b[2J"
    )


async def test_no_track_within_the_timeout_is_none() -> None:
    assert await wait_for_track(lambda: [], None, Changes(), 0.01) is None
    assert await wait_for_track(lambda: [], "front", Changes(), 0.01) is None


def test_pcm_is_cut_into_20_ms_frames_and_the_rest_waits() -> None:
    framer = PcmFramer(16000, 2)  # 20 ms: 320 samples of 4 bytes
    assert framer.frames(bytes(1000)) == []
    frames = framer.frames(bytes(range(256)) * 10)  # 1000 + 2560 bytes: 2 frames and 1000 left
    assert [len(f) for f in frames] == [1280, 1280]
    rest = framer.flush()
    assert len(rest) == 1280  # 250 samples padded to 320 (10 ms is 160)
    assert rest[1000:] == bytes(280)
    assert framer.flush() == b""
    framer.frames(bytes(8))
    framer.clear()
    assert framer.flush() == b""


def test_a_framer_needs_a_rate_and_channels() -> None:
    with pytest.raises(ValueError, match="0 Hz"):
        PcmFramer(0, 1)
