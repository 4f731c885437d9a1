"""The in-process link's camera, microphone and speaker keep the MediaLink contract."""

from __future__ import annotations

import asyncio

import pytest

from asimov_cli.media.frames import AudioChunk, VideoFrame
from asimov_cli.session.errors import NoCamera, NoMicrophone, ObserveOnly, UsageError
from asimov_cli.transports.inprocess import InProcessLink
from asimov_cli.transports.inprocess_media import InProcessMedia

RGB = bytes(range(12))  # 2x2 pixels


async def test_a_camera_delivers_only_frames_pushed_after_the_watch_began() -> None:
    link = InProcessLink()
    camera = await link.robot.media.open_camera("front", 2, 2)
    camera.push(RGB, 2, 2)  # before anyone watches: not kept
    frames: list[VideoFrame] = []
    watch = await link.client.media.watch_camera(frames.append)
    camera.push(RGB, 2, 2)
    await asyncio.sleep(0)
    assert [(f.track, f.width, f.sequence, f.rgb) for f in frames] == [("front", 2, 1, RGB)]
    await watch.close()
    camera.push(RGB, 2, 2)
    await asyncio.sleep(0)
    assert len(frames) == 1


async def test_video_is_newest_wins_for_a_reader_that_is_behind() -> None:
    link = InProcessLink()
    camera = await link.robot.media.open_camera("front", 2, 2)
    frames: list[VideoFrame] = []
    await link.client.media.watch_camera(frames.append)
    for n in range(3):
        camera.push(bytes([n]) * 12, 2, 2)
    await asyncio.sleep(0)
    assert [f.rgb[0] for f in frames] == [2]


async def test_a_camera_is_waited_for_then_named_cameras_are_listed() -> None:
    link = InProcessLink()

    async def publish_later() -> None:
        await asyncio.sleep(0.05)
        await link.robot.media.open_camera("front", 2, 2)
        await link.robot.media.open_camera("wrist", 2, 2)

    task = asyncio.create_task(publish_later())
    await link.client.media.watch_camera(lambda f: None, timeout=2)
    await task
    assert link.client.media.cameras() == ["front", "wrist"]
    with pytest.raises(UsageError, match="no camera named 'back'; its cameras: front, wrist"):
        await link.client.media.watch_camera(lambda f: None, camera="back", timeout=0.05)


async def test_no_camera_or_microphone_is_not_reached() -> None:
    link = InProcessLink()
    with pytest.raises(NoCamera) as camera:
        await link.client.media.watch_camera(lambda f: None, timeout=0.05)
    with pytest.raises(NoMicrophone) as microphone:
        await link.client.media.listen(lambda c: None, timeout=0.05)
    assert camera.value.exit_code == microphone.value.exit_code == 3


async def test_the_microphone_delivers_every_chunk_in_order() -> None:
    link = InProcessLink()
    mic = await link.robot.media.open_microphone("mic", 16000, 1)
    chunks: list[AudioChunk] = []
    await link.client.media.listen(chunks.append)
    for n in range(5):
        await mic.push(bytes([n, 0]) * 160)
    await asyncio.sleep(0)
    assert [(c.pcm[0], c.sample_rate, c.channels, c.samples_per_channel) for c in chunks] == [
        (n, 16000, 1, 160) for n in range(5)
    ]


async def test_the_speaker_reaches_the_robot_and_says_when_it_ends() -> None:
    link = InProcessLink()
    heard: list[AudioChunk] = []
    ended: list[str] = []
    link.robot.media.on_speaker(heard.append, ended.append)
    speaker = await link.client.media.open_speaker(8000, 2)
    await speaker.play(b"\x01\x00\x02\x00" * 80)  # 10 ms of stereo
    await speaker.drain()
    await speaker.close()
    await asyncio.sleep(0)
    assert [(c.track, c.sample_rate, c.channels, c.samples_per_channel) for c in heard] == [
        ("sim-client/asimov-speaker", 8000, 2, 80)
    ]
    assert ended == ["sim-client/asimov-speaker"]


async def test_the_speaker_paces_at_about_real_time() -> None:
    link = InProcessLink()
    link.robot.media.on_speaker(lambda c: None, lambda t: None)
    speaker = await link.client.media.open_speaker(1000, 1)
    loop = asyncio.get_running_loop()
    started = loop.time()
    for _ in range(5):
        await speaker.play(b"\x00\x00" * 100)  # 0.1 s each
    # 0.5 s handed over, at most 0.2 s ahead of the clock: it took at least 0.3 s.
    assert loop.time() - started >= 0.25


async def test_an_observe_link_publishes_no_speaker() -> None:
    media = InProcessMedia(watch_only=True)
    with pytest.raises(ObserveOnly):
        await media.client.open_speaker(16000, 1)
