"""`asimov sim`: run the simulated robot as a participant in a LiveKit room.

This is how to develop against a local server with no robot:

    livekit-server --dev
    asimov sim --url ws://localhost:7880 --api-key devkey --api-secret secret --room robot-1
    asimov --url ws://localhost:7880 --api-key devkey --api-secret secret --room robot-1 \\
        tail telemetry

It is the same model as `--sim`, speaking the real robot's wire: the `telemetry`
data track at 10 Hz, system events on `system`, commands from `commands`.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable, Coroutine
from pathlib import Path
from typing import IO, TYPE_CHECKING, Annotated, Any

import typer

from asimov_cli.commands import options
from asimov_cli.commands.connection import sim_config
from asimov_cli.commands.output import run_async, user_errors
from asimov_cli.config import ConnectionFlags, ConnectionOptions, validate_connection
from asimov_cli.session.errors import LinkError, UsageError

if TYPE_CHECKING:
    from asimov_cli.sim import ReceivedCommand, SimConfig

ROBOT = "Robot"
DEFAULT_IDENTITY = "asimov-sim"


def register(app: typer.Typer) -> None:
    """Add `sim` to the root app."""
    app.command("sim")(sim)


def sim(
    ctx: typer.Context,
    url: options.Url = None,
    room: options.Room = None,
    token: options.Token = None,
    api_key: options.ApiKey = None,
    api_secret: options.ApiSecret = None,
    profile: options.Profile = None,
    connect_timeout: options.ConnectTimeout = None,
    identity: Annotated[
        str,
        typer.Option(
            "--identity",
            metavar="ID",
            help="The robot's participant identity when minting a token "
            "(a --token carries its own).",
            rich_help_panel=ROBOT,
        ),
    ] = DEFAULT_IDENTITY,
    seed: Annotated[
        int, typer.Option("--seed", help="Seed for every random choice.", rich_help_panel=ROBOT)
    ] = 0,
    time_scale: Annotated[
        float,
        typer.Option(
            "--time-scale", min=0.001, help="Sim seconds per real second.", rich_help_panel=ROBOT
        ),
    ] = 1.0,
    start_mode: Annotated[
        str,
        typer.Option(
            "--start-mode", metavar="MODE", help="DAMP, STAND or MOVE.", rich_help_panel=ROBOT
        ),
    ] = "STAND",
    settings: Annotated[
        list[str] | None,
        typer.Option(
            "--set",
            metavar="KEY=VALUE",
            help="Any other simulator setting or fault knob, e.g. drop_fraction=0.2, "
            "stale_fw_ms=800, stop_telemetry_after_s=5, error_every_s=2 (repeatable).",
            rich_help_panel=ROBOT,
        ),
    ] = None,
    record: Annotated[
        Path | None,
        typer.Option(
            "--record",
            metavar="FILE",
            help="Append every command received, decoded, as one JSON line (- for stdout).",
            rich_help_panel=ROBOT,
        ),
    ] = None,
    duration: Annotated[
        float | None,
        typer.Option(
            "--duration",
            min=0.001,
            metavar="S",
            help="Leave after S seconds (default: run until Ctrl-C).",
            rich_help_panel=ROBOT,
        ),
    ] = None,
) -> None:
    """Run the simulated robot in a LiveKit room until Ctrl-C."""
    with user_errors():
        parent = ctx.parent.params if ctx.parent is not None else {}
        if parent.get("sim"):
            raise UsageError("`asimov sim` joins a LiveKit room; --sim is for the in-process robot")
        if parent.get("sim_set"):
            raise UsageError("--sim-set is for --sim; give `asimov sim` its settings with --set")
        if parent.get("robot"):
            raise UsageError("--robot names the robot to talk to; `asimov sim` takes --identity")
        if parent.get("replay"):
            raise UsageError("`asimov sim` is a robot; --replay plays a recording instead of one")
        if parent.get("record"):
            raise UsageError(
                "--record records a client's session; `asimov sim --record FILE` logs the "
                "commands the simulated robot receives"
            )
        flags = ConnectionFlags(
            url=url or parent.get("url"),
            room=room or parent.get("room"),
            token=token or parent.get("token"),
            api_key=api_key or parent.get("api_key"),
            api_secret=api_secret or parent.get("api_secret"),
            profile=profile or parent.get("profile"),
            connect_timeout=connect_timeout or parent.get("connect_timeout"),
        )
        resolved = options.build_connection_options(flags)
        validate_connection(resolved)
        from asimov_cli.model.modes import parse_mode  # protobuf: not for --help

        try:
            parse_mode(start_mode)
        except ValueError as error:
            raise UsageError(f"--start-mode: {error}") from None
        explicit = (
            f"seed={seed}",
            f"time_scale={time_scale}",
            f"start_mode={start_mode}",
            f"armed={start_mode.strip().upper() != 'DAMP'}",
        )
        config = sim_config((*explicit, *(settings or ())))
    run_async(_serve(resolved, identity, config, record, duration))


async def _serve(
    conn: ConnectionOptions,
    identity: str,
    config: SimConfig,
    record: Path | None,
    duration: float | None,
) -> None:
    from asimov_cli.sim import SimRobot, SimRunner
    from asimov_cli.transports.livekit import LiveKitRobotEndpoint, mint_token

    assert conn.url is not None  # validate_connection checked it
    token = conn.token
    if not token:
        assert conn.api_key and conn.api_secret and conn.room
        token = mint_token(conn.api_key, conn.api_secret, conn.room, identity, robot=True)
    endpoint = LiveKitRobotEndpoint(conn.url, token, connect_timeout=conn.connect_timeout)
    robot = SimRobot(config)
    sink = _open_record(record)
    runner = SimRunner(robot, endpoint, on_received=_recorder(sink))
    joined = False
    try:
        async with runner:
            joined = True
            print(
                f"asimov sim: robot {endpoint.identity} in room {endpoint.room_name} at {conn.url}"
                f" (seed {config.seed}, {config.start_mode}, time scale {config.time_scale:g});"
                " Ctrl-C to leave",
                file=sys.stderr,
                flush=True,
            )
            await _serve_until(duration, endpoint.lost.wait(), runner.wait_stopped())
            if endpoint.lost.is_set():
                raise LinkError(
                    f"robot {endpoint.identity} was disconnected from room {endpoint.room_name} "
                    f"({endpoint.lost_reason})"
                )
            if runner.failure is not None:
                raise LinkError(f"the simulated robot stopped: {runner.failure}")
    finally:
        if sink is not None and sink is not sys.stdout:
            sink.close()
        if joined:
            print(
                f"asimov sim: left after {len(robot.commands)} commands, "
                f"{runner.frames_pushed} frames sent, {runner.frames_refused} refused by the link",
                file=sys.stderr,
                flush=True,
            )


async def _serve_until(duration: float | None, *events: Coroutine[Any, Any, object]) -> None:
    """Wait for the first of: `duration` seconds (None: forever), or any of `events`."""
    import asyncio  # here, not at the top: `asimov --help` never needs it

    waits = [asyncio.ensure_future(event) for event in events]
    if duration is not None:
        waits.append(asyncio.ensure_future(asyncio.sleep(duration)))
    try:
        await asyncio.wait(waits, return_when=asyncio.FIRST_COMPLETED)
    finally:
        for wait in waits:
            wait.cancel()
        await asyncio.gather(*waits, return_exceptions=True)


def _open_record(path: Path | None) -> IO[str] | None:
    if path is None:
        return None
    if str(path) == "-":
        return sys.stdout
    try:
        return path.open("a", encoding="utf-8")
    except OSError as error:
        raise UsageError(f"cannot write --record {path}: {error.strerror}") from None


def _recorder(sink: IO[str] | None) -> Callable[[ReceivedCommand], None] | None:
    return None if sink is None else lambda received: _write_record(sink, received)


def _write_record(sink: IO[str], received: ReceivedCommand) -> None:
    from google.protobuf import json_format

    line = {
        "received_us": received.received_us,
        "kind": received.kind,
        "applied": received.applied,
        "note": received.note,
        "mode_after": str(received.mode_after),
        "payload_hex": received.payload.hex(),
        "command": json_format.MessageToDict(received.command, preserving_proto_field_name=True),
    }
    sink.write(json.dumps(line, separators=(",", ":")) + "\n")
    sink.flush()
