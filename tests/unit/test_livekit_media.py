"""LiveKitMedia without a server: which publication is subscribed when, and what is refused.

The room, the robot and its publications are small stand-ins with the
attributes the SDK's have; no track is ever delivered here, so no stream is
started (tests/e2e/test_media_livekit.py has the real server).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest

from asimov_cli.session.errors import (
    AuthError,
    LinkError,
    NoCamera,
    NoMicrophone,
    ObserveOnly,
    UsageError,
)
from asimov_cli.transports.livekit_media import AUDIO, VIDEO, LiveKitMedia


class Publication:
    def __init__(self, name: str, kind: int) -> None:
        self.name = name
        self.kind = kind
        self.sid = f"TR_{name}"
        self.subscribed = False
        self.track: object | None = None
        self.audio_features: list[int] = []
        self.asked: list[bool] = []

    def set_subscribed(self, subscribed: bool) -> None:
        self.asked.append(subscribed)


class Robot:
    identity = "robot-7"

    def __init__(self, *publications: Publication) -> None:
        self.track_publications = {p.sid: p for p in publications}


class Permissions:
    def __init__(self, can_publish: bool) -> None:
        self.can_publish = can_publish
        self.can_publish_sources: list[int] = []


class Me:
    identity = "operator"

    def __init__(self, can_publish: bool) -> None:
        self.permissions = Permissions(can_publish)


class Room:
    def __init__(self, *, can_publish: bool = True) -> None:
        self.handlers: dict[str, list[Callable[..., None]]] = {}
        self.local_participant = Me(can_publish)

    def on(self, event: str, handler: Callable[..., None]) -> None:
        self.handlers.setdefault(event, []).append(handler)

    def emit(self, event: str, *args: Any) -> None:
        for handler in self.handlers.get(event, []):
            handler(*args)

    def isconnected(self) -> bool:
        return True


class Here:
    """Which robot is in the room now (None: it left)."""

    def __init__(self, robot: Robot | None) -> None:
        self.robot = robot


def media_for(here: Here, room: Room | None = None, *, watch_only: bool = False) -> LiveKitMedia:
    media = LiveKitMedia(
        lambda: room,  # type: ignore[arg-type,return-value]
        lambda: here.robot,  # type: ignore[arg-type,return-value]
        watch_only=watch_only,
        publish_timeout=1.0,
    )
    if room is not None:
        media.attach(room)  # type: ignore[arg-type]
    return media


async def test_a_track_is_subscribed_for_its_first_reader_and_dropped_after_its_last() -> None:
    front, rear = Publication("front", VIDEO), Publication("rear", VIDEO)
    microphone = Publication("microphone", AUDIO)
    media = media_for(Here(Robot(front, microphone, rear)))
    assert media.cameras() == ["front", "rear"]
    assert front.asked == rear.asked == microphone.asked == []  # nothing read: nothing decoded
    one = await media.watch_camera(lambda frame: None)
    two = await media.watch_camera(lambda frame: None, camera="front")
    assert front.asked == [True] and rear.asked == []
    await one.close()
    assert front.asked == [True]
    await two.close()
    assert front.asked == [True, False]
    listening = await media.listen(lambda chunk: None)
    assert microphone.asked == [True]
    await listening.close()
    assert microphone.asked == [True, False]


async def test_no_camera_no_microphone_and_a_wrong_name() -> None:
    here = Here(None)
    media = media_for(here)
    with pytest.raises(NoCamera, match=r"published no video track within 0\.05 s"):
        await media.watch_camera(lambda frame: None, timeout=0.05)
    here.robot = Robot(Publication("front", VIDEO))
    with pytest.raises(NoMicrophone, match="robot robot-7 published no audio track"):
        await media.listen(lambda chunk: None, timeout=0.05)
    with pytest.raises(
        UsageError, match="robot robot-7 has no camera named 'rear'; its cameras: front"
    ):
        await media.watch_camera(lambda frame: None, camera="rear", timeout=0.2)


async def test_a_reader_follows_its_camera_when_the_robot_leaves_and_comes_back() -> None:
    room = Room()
    old = Publication("front", VIDEO)
    here = Here(Robot(old))
    media = media_for(here, room)
    reading = await media.watch_camera(lambda frame: None)
    assert old.asked == [True]
    here.robot = None
    room.emit("participant_disconnected", object())
    assert media.cameras() == [] and old.asked == [True]  # gone with the robot: nothing to undo
    new = Publication("front", VIDEO)
    here.robot = Robot(new)
    room.emit("track_published", new, here.robot)
    assert new.asked == [True]
    await reading.close()
    assert new.asked == [True, False]


async def test_the_speaker_is_refused_unpublished_to_a_watcher_and_a_token_without_publish() -> (
    None
):
    here = Here(Robot())
    with pytest.raises(ObserveOnly, match="observe credential"):
        await media_for(here, Room(), watch_only=True).open_speaker(16000, 1)
    with pytest.raises(AuthError, match=r"operator publish audio.*lacks canPublish"):
        await media_for(here, Room(can_publish=False)).open_speaker(16000, 1)
    with pytest.raises(LinkError, match="not connected"):
        await media_for(here).open_speaker(16000, 1)
    with pytest.raises(UsageError, match="mono or stereo"):
        await media_for(here, Room()).open_speaker(16000, 3)
    with pytest.raises(UsageError, match="outside 8000 to 96000 Hz"):
        await media_for(here, Room()).open_speaker(4000, 1)
