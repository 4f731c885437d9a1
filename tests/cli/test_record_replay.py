"""`--record`, `asimov record` and `--replay` on the simulator, in-process.

Recordings are read back with the MCAP project's reader and the maker's
classes; what a replay prints is compared with what the file holds.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from asimov_protocol.v1 import edge_cloud_pb2 as maker
from cli_helpers import FAST, Run, ndjson
from mcap.reader import make_reader

from asimov_cli.sim import SimRobot


def recorded(path: Path) -> dict[str, list[tuple[int, int, bytes]]]:
    """topic -> [(log_time_ns, publish_time_ns, data)], with the MCAP project's reader."""
    topics: dict[str, list[tuple[int, int, bytes]]] = {}
    with path.open("rb") as stream:
        for _schema, channel, message in make_reader(stream).iter_messages(log_time_order=False):
            entry = (message.log_time, message.publish_time, message.data)
            topics.setdefault(channel.topic, []).append(entry)
    return topics


def metadata(path: Path) -> dict[str, dict[str, str]]:
    with path.open("rb") as stream:
        return {m.name: dict(m.metadata) for m in make_reader(stream).iter_metadata()}


@pytest.fixture
def walked(run: Run, sim_robots: list[SimRobot], tmp_path: Path) -> tuple[Path, SimRobot]:
    """A recording of a 0.6 s walk on the simulator, and the robot that received it."""
    path = tmp_path / "walk.mcap"
    result = run(*FAST, "--record", str(path), "walk", "--vx", "0.2", "--duration", "0.6")
    assert result.exit_code == 0, result.stderr
    return path, sim_robots[0]


def test_a_walk_records_exactly_the_bytes_the_robot_received(walked: tuple[Path, SimRobot]) -> None:
    path, robot = walked
    topics = recorded(path)
    commands = topics["commands"]
    assert [data for _log, _pub, data in commands] == [c.payload for c in robot.commands]
    decoded = [maker.CloudCommand.FromString(data) for _log, _pub, data in commands]
    assert decoded[-1].velocity.vx == 0.0 and decoded[0].velocity.vx == pytest.approx(0.2)
    assert [pub for _log, pub, _data in commands] == [c.timestamp_us * 1000 for c in decoded]
    frames = [maker.EdgeTelemetry.FromString(data) for _log, _pub, data in topics["telemetry"]]
    assert len(frames) >= 5 and all(len(f.joint_pos) == 25 for f in frames)
    assert [pub for _log, pub, _data in topics["telemetry"]] == [
        f.timestamp_us * 1000 for f in frames
    ]
    log_times = [log for _log_time in topics.values() for log, _pub, _data in _log_time]
    assert all(log > 1_600_000_000 * 10**9 for log in log_times)  # wall-clock ns
    about = metadata(path)
    assert about["asimov"]["source"] == "sim" and about["asimov"]["asimov_version"]
    assert about["asimov"]["protocol"] == "cloud"
    assert about["sim"]["telemetry_hz"] == "50.0"


def test_replay_to_tail_json_gives_the_recorded_frames_in_order(
    run: Run, walked: tuple[Path, SimRobot]
) -> None:
    path, _robot = walked
    result = run("--replay", str(path), "--replay-speed", "max", "tail", "telemetry", "--json")
    assert result.exit_code == 0, result.stderr
    lines = ndjson(result.stdout)
    topics = recorded(path)
    assert [line["received_us"] for line in lines] == [
        log // 1000 for log, *_ in topics["telemetry"]
    ]
    frames = [maker.EdgeTelemetry.FromString(data) for *_, data in topics["telemetry"]]
    assert [line["sequence"] for line in lines] == [f.sequence for f in frames]
    assert [line["timestamp_us"] for line in lines] == [f.timestamp_us for f in frames]
    assert [line["fw_mode"] for line in lines] == [
        maker.FirmwareMode.Name(f.fw_mode) for f in frames
    ]
    events = run("--replay", str(path), "--replay-speed", "max", "tail", "events", "--json")
    assert events.exit_code == 0, events.stderr
    assert len(ndjson(events.stdout)) == len(topics["events"])


def test_a_recording_replays_what_tail_printed_while_recording(run: Run, tmp_path: Path) -> None:
    path = tmp_path / "tail.mcap"
    live = run(*FAST, "--record", str(path), "tail", "telemetry", "--json", "--count", "8")
    assert live.exit_code == 0, live.stderr
    again = run("--replay", str(path), "--replay-speed", "max", "tail", "telemetry", "--json")
    assert again.exit_code == 0, again.stderr
    # The recording may hold a frame or two that came after the eighth.
    assert ndjson(again.stdout)[:8] == ndjson(live.stdout)


def test_loop_starts_the_recording_over(run: Run, walked: tuple[Path, SimRobot]) -> None:
    path, _robot = walked
    held = len(recorded(path)["telemetry"])
    result = run(
        "--replay", str(path), "--replay-speed", "max", "--loop",
        "tail", "telemetry", "--json", "--count", str(2 * held + 1),
    )  # fmt: skip
    assert result.exit_code == 0, result.stderr
    sequences = [line["sequence"] for line in ndjson(result.stdout)]
    assert sequences[:held] == sequences[held : 2 * held]
    assert sequences[2 * held] == sequences[0]


def test_record_writes_a_file_until_its_duration(run: Run, tmp_path: Path) -> None:
    path = tmp_path / "r.mcap"
    result = run(*FAST, "record", str(path), "--duration", "0.8", "--json")
    assert result.exit_code == 0, result.stderr
    summary = json.loads(result.stdout)
    topics = recorded(path)
    assert summary["telemetry"] == len(topics["telemetry"]) >= 10
    assert summary["events"] == len(topics.get("events", []))
    assert summary["commands"] == 0 and "commands" not in topics
    assert summary["bytes"] == path.stat().st_size and summary["ended_by"] == "duration"
    assert summary["protocol"] == "cloud"


def test_an_existing_file_is_kept_and_nothing_is_sent(
    run: Run, sim_robots: list[SimRobot], tmp_path: Path
) -> None:
    path = tmp_path / "taken.mcap"
    path.write_text("keep me")
    result = run(*FAST, "--record", str(path), "walk", "--vx", "0.2", "--duration", "0.3")
    assert result.exit_code == 2
    assert result.stderr.splitlines() == [
        f"asimov: error: {path} already exists; choose another name or delete it"
    ]
    assert path.read_text() == "keep me" and sim_robots == []


def test_an_unwritable_path_is_exit_1_before_anything_is_sent(
    run: Run, sim_robots: list[SimRobot], tmp_path: Path
) -> None:
    path = tmp_path / "no-such-dir" / "r.mcap"
    result = run(*FAST, "--record", str(path), "walk", "--vx", "0.2", "--duration", "0.3")
    assert result.exit_code == 1
    assert result.stderr.splitlines() == [
        f"asimov: error: cannot record to {path}: No such file or directory"
    ]
    assert sim_robots == []
    assert run(*FAST, "record", str(path)).exit_code == 1


@pytest.mark.parametrize(
    "verb",
    [
        ["walk", "--vx", "0.2", "--duration", "0.5"],
        ["stop"],
        ["stand"],
        ["damp", "--yes"],
        ["play-trajectory", "examples/wave.json"],
        ["play-trajectory", "--id", "wave"],
    ],
)
def test_every_verb_that_sends_refuses_a_recording(
    run: Run, walked: tuple[Path, SimRobot], verb: list[str]
) -> None:
    path, _robot = walked
    before = path.read_bytes()
    result = run("--replay", str(path), *verb)
    assert result.exit_code == 2, result.stderr
    (line,) = result.stderr.splitlines()
    assert line == (
        f"asimov: error: `asimov {verb[0]}` sends commands and the recording {path} "
        "cannot take any; nothing was sent"
    )
    assert result.stdout == "" and path.read_bytes() == before


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["--replay", "f.mcap", "--sim"],
            "--replay plays a recording; it cannot be used with --sim",
        ),
        (["--replay", "f.mcap", "--url", "ws://127.0.0.1:9"], "it cannot be used with --url"),
        (["--replay", "f.mcap", "--record", "g.mcap"], "--record cannot be used with --replay"),
        (["--sim", "--replay-speed", "2"], "--replay-speed only applies with --replay"),
        (["--sim", "--loop"], "--loop only applies with --replay"),
        (["--replay", "f.mcap", "--replay-speed", "0"], "--replay-speed must be a number"),
        (["--replay", "f.mcap", "--replay-speed", "fast"], "--replay-speed must be a number"),
        (["--replay", "f.mcap", "--replay-speed", "nan"], "--replay-speed must be a number"),
        (["--replay", "f.mcap", "--replay-speed", "inf"], "--replay-speed must be a number"),
        (["--replay", "f.mcap", "--sim-set", "seed=1"], "--sim-set only applies with --sim"),
        (["--replay", "f.mcap", "sim"], "`asimov sim` is a robot; --replay plays a recording"),
    ],
)
def test_bad_recording_options_are_one_line_and_exit_2(
    run: Run, args: list[str], message: str
) -> None:
    result = run(*args, "tail", "telemetry") if args[-1] != "sim" else run(*args)
    assert result.exit_code == 2
    (line,) = result.stderr.splitlines()
    assert message in line and line.startswith("asimov: error: ")


def test_a_file_that_is_not_mcap_is_exit_2(run: Run, tmp_path: Path) -> None:
    path = tmp_path / "noise.mcap"
    path.write_bytes(bytes(range(256)) * 8)
    result = run("--replay", str(path), "tail", "telemetry")
    assert result.exit_code == 2
    assert result.stderr.splitlines() == [f"asimov: error: {path} is not an MCAP recording"]
    missing = run("--replay", str(tmp_path / "nope.mcap"), "diag")
    assert missing.exit_code == 2 and "No such file or directory" in missing.stderr


def test_a_truncated_file_plays_up_to_the_damage_then_exit_2(
    run: Run, walked: tuple[Path, SimRobot], tmp_path: Path
) -> None:
    path, _robot = walked
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) - 100])  # the summary is gone, every chunk is whole
    result = run("--replay", str(cut), "--replay-speed", "max", "tail", "telemetry", "--json")
    assert result.exit_code == 2
    assert [line["sequence"] for line in ndjson(result.stdout)] == [
        maker.EdgeTelemetry.FromString(data).sequence for *_, data in recorded(path)["telemetry"]
    ]
    (line,) = result.stderr.splitlines()
    assert line.startswith(f"asimov: error: {cut}: the recording is damaged after ")
    assert "mcap recover" in line


def test_diag_and_alerts_read_a_recording(run: Run, tmp_path: Path) -> None:
    path = tmp_path / "diag.mcap"
    assert run(*FAST, "record", str(path), "--duration", "1.5").exit_code == 0
    diag = run("--replay", str(path), "--replay-speed", "max", "diag", "--json", "--window", "0.1")
    assert diag.exit_code == 0, diag.stderr
    (report,) = ndjson(diag.stdout)
    assert report["diagnostics"]["provisioned"] is True  # type: ignore[index]
    # The link as it was recorded (50 Hz), not as fast as the replay went.
    assert 45 < report["link"]["rate_hz"] < 55  # type: ignore[index,operator]
    alerts = run("--replay", str(path), "--replay-speed", "max", "alerts", "--json")
    assert alerts.exit_code == 0, alerts.stderr
    assert ndjson(alerts.stdout)[0]["alerts"] == []


def test_stats_on_a_replay_measures_the_link_as_recorded(run: Run, tmp_path: Path) -> None:
    path = tmp_path / "lossy.mcap"
    live = run(
        "--sim", "--sim-set", "telemetry_hz=50", "--sim-set", "drop_fraction=0.2",
        "--sim-set", "seed=7", "--record", str(path), "stats", "--duration", "3", "--json",
    )  # fmt: skip
    assert live.exit_code == 0, live.stderr
    replayed = run("--replay", str(path), "--replay-speed", "max", "stats", "--json")
    assert replayed.exit_code == 0, replayed.stderr  # the recording ended the window
    (was,) = ndjson(live.stdout)
    (now,) = ndjson(replayed.stdout)
    assert now["source"] == "recording"
    held = recorded(path)["telemetry"]
    assert now["frames"] == len(held) >= was["frames"]  # type: ignore[operator]
    assert abs(now["rate_hz"] - was["rate_hz"]) <= 0.05 * was["rate_hz"]  # type: ignore[operator]
    assert abs(now["loss"] - was["loss"]) <= 0.02  # type: ignore[operator]


def test_a_played_trajectory_is_recorded_frame_for_frame(
    run: Run, sim_robots: list[SimRobot], tmp_path: Path
) -> None:
    path = tmp_path / "wave.mcap"
    result = run(*FAST, "--record", str(path), "play-trajectory", "examples/wave.json")
    assert result.exit_code == 0, result.stderr
    (robot,) = sim_robots
    sent = [data for *_, data in recorded(path)["commands"]]
    assert sent == [c.payload for c in robot.commands]
    kinds = [maker.CloudCommand.FromString(data).WhichOneof("command") for data in sent]
    assert kinds.count("trajectory") >= 10 and kinds[-1] == "mode"  # ends with STAND


def test_a_session_that_never_opened_leaves_no_file(run: Run, tmp_path: Path) -> None:
    path = tmp_path / "r.mcap"
    closed_port = ("--url", "ws://127.0.0.1:9", "--api-key", "k", "--api-secret", "s")
    result = run(
        *closed_port, "--room", "r", "--connect-timeout", "1", "--record", str(path),
        "tail", "telemetry",
    )  # fmt: skip
    assert result.exit_code == 1
    assert "cannot reach LiveKit server" in result.stderr
    assert not path.exists()  # so the same command can simply be run again


def test_a_recording_without_telemetry_is_exit_3_for_the_readers_of_telemetry(
    run: Run, tmp_path: Path
) -> None:
    from asimov_cli.recording.writer import Recorder
    from asimov_cli.wire import edge_cloud_pb2 as pb

    path = tmp_path / "events-only.mcap"
    recorder = Recorder.create(path)
    event = pb.EdgeEvent(sequence=1, diagnostics=pb.EdgeDiagnostics(provisioned=True))
    recorder.on_event(event.SerializeToString(), 1_700_000_000_000_000, event)
    recorder.finish()
    for verb in (["tail", "telemetry"], ["stats"], ["alerts"]):
        result = run("--replay", str(path), "--replay-speed", "max", *verb)
        assert result.exit_code == 3, (verb, result.stderr)
        assert result.stderr.splitlines() == ["asimov: error: the recording holds no telemetry"]
    diag = run("--replay", str(path), "--replay-speed", "max", "diag", "--json")
    assert diag.exit_code == 0, diag.stderr
    assert ndjson(diag.stdout)[0]["link"]["frames"] == 0  # type: ignore[index]
