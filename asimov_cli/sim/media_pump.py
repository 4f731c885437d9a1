"""The simulated robot's media loop: its camera and microphone out, its speaker in.

`SimRunner` starts one over any endpoint that has media (`RobotEndpoint.media`:
the in-process link of `--sim`, LiveKit for `asimov sim`). It publishes the
camera as `CAMERA_TRACK` (`camera_width` x `camera_height` at `camera_fps`;
`camera_fps=0`: no camera) and the microphone as `MICROPHONE_TRACK` (a tone
of `mic_tone_hz` at `mic_sample_rate`, mono; `mic_sample_rate=0` or
`mic_tone_hz=0`: no microphone), and hears every audio track a client
publishes (`sim.speaker_log`).

It must never delay the telemetry tick, so each turn is short: a frame is
drawn (about 1 ms at 320x240: `bench/sim_camera_draw.py`; in a worker thread
above 640x480) only when the link says somebody watches (`CameraOut.watched`),
a chunk only when somebody listens (`MicrophoneOut.heard`). Unwatched, the
camera ticks at its rate doing nothing; unheard, the microphone looks again
every `IDLE_POLL_S`. A failing link stops the media with a warning, never
the robot.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
from collections.abc import Callable, Coroutine
from typing import IO, Any, Protocol

from asimov_cli.session.media import CameraOut, MicrophoneOut, RobotMedia
from asimov_cli.sim.camera import CameraSubject, SimCamera
from asimov_cli.sim.config import SimConfig
from asimov_cli.sim.microphone import SimMicrophone
from asimov_cli.sim.speaker_log import HeardTrack, SpeakerLog

log = logging.getLogger(__name__)

CAMERA_TRACK = "camera"
MICROPHONE_TRACK = "microphone"
IDLE_POLL_S = 0.1
"""How often an unheard microphone looks whether somebody listens now."""
THREAD_PIXELS = 640 * 480
"""A bigger frame is drawn in a worker thread (a few ms or more), not on the event loop."""


class MediaSubject(CameraSubject, Protocol):
    """What the media loop reads of the robot (`SimRobot` is one, never imported here)."""

    @property
    def config(self) -> SimConfig: ...
    @property
    def heard(self) -> list[HeardTrack]: ...
    @property
    def clock_us(self) -> Callable[[], int]: ...


class MediaPump:
    """Runs the robot's camera, microphone and speaker log over `media` (`start`, `stop`).

    Counters: `frames_sent` (camera frames drawn and pushed), `chunks_sent`
    (microphone chunks pushed). `speaker_sink` gets the speaker log's JSON lines.
    """

    def __init__(
        self,
        robot: MediaSubject,
        media: RobotMedia,
        *,
        speaker_sink: IO[str] | None = None,
    ) -> None:
        self.robot = robot
        self.media = media
        self.speaker = SpeakerLog(robot.heard, speaker_sink, robot.clock_us)
        self.frames_sent = 0
        self.chunks_sent = 0
        self.camera: SimCamera | None = None
        self.microphone: SimMicrophone | None = None
        self._tasks: list[asyncio.Task[None]] = []

    async def start(self) -> None:
        """Hear the speaker, publish the camera and the microphone, and start their loops."""
        config = self.robot.config
        self.media.on_speaker(self.speaker.on_chunk, self.speaker.on_end)
        if config.camera_fps > 0:
            camera = SimCamera(config.camera_width, config.camera_height)
            try:
                out = await self.media.open_camera(CAMERA_TRACK, camera.width, camera.height)
            except Exception as error:  # the robot goes on without its camera
                log.warning("the simulated robot could not publish its camera: %s", error)
            else:
                self.camera = camera
                self._spawn(self._camera_loop(camera, out, config.camera_fps), "sim-camera")
        if config.mic_sample_rate > 0 and config.mic_tone_hz > 0:
            microphone = SimMicrophone(config.mic_tone_hz, config.mic_sample_rate)
            try:
                mic_out = await self.media.open_microphone(
                    MICROPHONE_TRACK, microphone.sample_rate, microphone.channels
                )
            except Exception as error:
                log.warning("the simulated robot could not publish its microphone: %s", error)
            else:
                self.microphone = microphone
                self._spawn(self._microphone_loop(microphone, mic_out), "sim-microphone")

    def _spawn(self, loop: Coroutine[Any, Any, None], name: str) -> None:
        task = asyncio.create_task(loop, name=name)
        task.add_done_callback(self._task_ended)
        self._tasks.append(task)

    @staticmethod
    def _task_ended(task: asyncio.Task[None]) -> None:
        if not task.cancelled() and task.exception() is not None:
            error = task.exception()
            log.warning("the simulated robot's %s stopped: %s", task.get_name(), error)

    async def stop(self) -> None:
        """Stop the loops and write the record of every speaker track still open."""
        tasks, self._tasks = self._tasks, []
        for task in tasks:
            task.cancel()
        for task in tasks:
            with contextlib.suppress(BaseException):
                await task
        self.speaker.close()

    async def _camera_loop(self, camera: SimCamera, out: CameraOut, fps: float) -> None:
        loop = asyncio.get_running_loop()
        period = 1.0 / fps
        deadline = loop.time()
        frame_no = 0  # counts camera ticks, drawn or not: a gap in the counter is a lost frame
        while True:
            frame_no += 1
            if out.watched:
                view = camera.view(self.robot)  # read on the loop: the robot is not thread-safe
                if camera.width * camera.height > THREAD_PIXELS:
                    rgb = await asyncio.to_thread(self._draw, camera, view, frame_no)
                else:
                    rgb = self._draw(camera, view, frame_no)
                out.push(rgb, camera.width, camera.height)
                self.frames_sent += 1
            deadline += period
            now = loop.time()
            if deadline < now:  # fell behind: do not try to catch up
                deadline = now
            await asyncio.sleep(deadline - now)

    def _draw(self, camera: SimCamera, view: tuple[float, float, str], frame_no: int) -> bytes:
        return camera.picture(view, frame_no, self.robot.clock_us()).tobytes()

    async def _microphone_loop(self, microphone: SimMicrophone, out: MicrophoneOut) -> None:
        loop = asyncio.get_running_loop()
        while True:
            if not out.heard:
                await asyncio.sleep(IDLE_POLL_S)
                continue
            microphone.start(loop.time())
            while out.heard:
                await out.push(microphone.next_chunk(loop.time()))
                self.chunks_sent += 1
                await asyncio.sleep(max(0.0, microphone.due() - loop.time()))
