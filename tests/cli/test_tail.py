"""`asimov tail telemetry|events` against the simulator: what reaches stdout and stderr."""

from __future__ import annotations

import pytest
from cli_helpers import FAST, Run, ndjson

from asimov_cli.model.joints import JOINT_NAMES
from asimov_cli.wire import edge_cloud_pb2 as pb

TELEMETRY_FIELDS = {f.name for f in pb.EdgeTelemetry.DESCRIPTOR.fields}
EVENT_FIELDS = {f.name for f in pb.EdgeEvent.DESCRIPTOR.fields}


def test_json_count_prints_that_many_complete_frames(run: Run) -> None:
    result = run(*FAST, "tail", "telemetry", "--json", "--count", "20")
    assert result.exit_code == 0, result.stderr
    frames = ndjson(result.stdout)
    assert len(frames) == 20
    for frame in frames:
        assert set(frame) == TELEMETRY_FIELDS | {"protocol", "received_us"}
        assert frame["protocol"] == "cloud"
        assert frame["fw_mode"] == "FW_MODE_STAND"
        assert isinstance(frame["joint_pos"], list) and len(frame["joint_pos"]) == 25
        assert (
            isinstance(frame["received_us"], int) and frame["received_us"] > 1_600_000_000 * 10**6
        )
    sequences = [frame["sequence"] for frame in frames]
    assert sequences == sorted(sequences) and len(set(sequences)) == 20
    assert result.stderr == ""


def test_field_keeps_only_those_fields_plus_received_us(run: Run) -> None:
    result = run(
        *FAST, "tail", "telemetry", "--json", "-n", "3", "--field", "joint_temp", "-f", "sequence"
    )
    assert result.exit_code == 0, result.stderr
    frames = ndjson(result.stdout)
    assert len(frames) == 3
    # Wire order, whatever the order asked for; received_us last.
    assert [list(frame) for frame in frames] == [
        ["sequence", "joint_temp", "protocol", "received_us"]
    ] * 3


def test_unknown_field_is_one_line_before_connecting(run: Run) -> None:
    # No --sim and no URL: reaching the connection step would be a different error.
    result = run("tail", "telemetry", "--field", "joint_tmp")
    assert result.exit_code == 2
    assert result.stdout == ""
    lines = result.stderr.splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("asimov: error: unknown telemetry field 'joint_tmp'; valid fields: ")
    assert "joint_temp" in lines[0] and "received_us" in lines[0]
    assert "Traceback" not in result.stderr


def test_once_prints_one_human_line(run: Run) -> None:
    result = run(*FAST, "tail", "telemetry", "--once")
    assert result.exit_code == 0, result.stderr
    lines = result.stdout.splitlines()
    assert len(lines) == 1
    line = lines[0]
    assert line.startswith("#") and " STAND " in line
    assert "fw_age " in line and "tilt " in line and "gz -1.00" in line
    assert any(f"°C {name}" in line for name in JOINT_NAMES)
    assert "\x1b[" not in line  # not a terminal: no colour codes


def test_once_and_count_together_are_refused(run: Run) -> None:
    result = run(*FAST, "tail", "telemetry", "--once", "--count", "2")
    assert result.exit_code == 2
    assert result.stderr == "asimov: error: --once and --count cannot be used together\n"


def test_human_selected_fields_print_as_pairs(run: Run) -> None:
    result = run(*FAST, "tail", "telemetry", "--once", "-f", "fw_mode")
    assert result.exit_code == 0, result.stderr
    assert result.stdout.startswith('fw_mode="FW_MODE_STAND"  protocol="cloud"  received_us=')


def test_colour_follows_force_color_and_no_color(run: Run) -> None:
    coloured = run(*FAST, "tail", "telemetry", "--once", env={"FORCE_COLOR": "1"})
    assert "\x1b[" in coloured.stdout
    plain = run(*FAST, "tail", "telemetry", "--once", env={"FORCE_COLOR": "1", "NO_COLOR": "1"})
    assert plain.exit_code == 0 and "\x1b[" not in plain.stdout and " STAND " in plain.stdout


def test_no_first_frame_is_not_reached(run: Run) -> None:
    result = run(
        *FAST, "--sim-set", "stop_telemetry_after_s=0", "tail", "telemetry", "--timeout", "0.5"
    )
    assert result.exit_code == 3
    assert result.stderr == "asimov: error: no telemetry within 0.5 s\n"


def test_telemetry_stopping_mid_stream_warns_then_gives_up(run: Run) -> None:
    result = run(
        *FAST,
        "--sim-set",
        "stop_telemetry_after_s=0.3",
        "tail",
        "telemetry",
        "--json",
        "--gap-timeout",
        "3",
    )
    assert result.exit_code == 1
    assert len(ndjson(result.stdout)) >= 1
    assert result.stderr == (
        "asimov: warning: no telemetry for 2 s (link lost); waiting — Ctrl-C to stop\n"
        "asimov: error: telemetry stopped: nothing for 3 s (link lost)\n"
    )


def test_events_show_diagnostics(run: Run) -> None:
    result = run("--sim", "tail", "events", "--count", "2")
    assert result.exit_code == 0, result.stderr
    lines = result.stdout.splitlines()
    assert len(lines) == 2
    assert all(
        "diagnostics" in line and "onnx " in line and "CAN errors 0" in line for line in lines
    )


def test_events_json_and_kind_filter(run: Run) -> None:
    sim = ("--sim", "--sim-set", "time_scale=10", "--sim-set", "error_every_s=2")
    result = run(*sim, "tail", "events", "--json", "--kind", "ERROR", "--count", "2")
    assert result.exit_code == 0, result.stderr
    events = ndjson(result.stdout)
    assert len(events) == 2
    for event in events:
        assert set(event) == EVENT_FIELDS | {"protocol", "received_us"}
        assert event["diagnostics"] is None and event["controller"] is None
        error = event["error"]
        assert (
            isinstance(error, dict)
            and error["code"]
            and error["subsystem"].startswith("SUBSYSTEM_")
        )


def test_events_human_error_line_names_subsystem_and_code(run: Run) -> None:
    sim = ("--sim", "--sim-set", "time_scale=10", "--sim-set", "error_every_s=2")
    result = run(*sim, "tail", "events", "-k", "error", "--once")
    assert result.exit_code == 0, result.stderr
    kind, subsystem, rest = result.stdout.split()[1:4]
    assert kind == "error"
    assert subsystem in {
        name.removeprefix("SUBSYSTEM_") for name in pb.Subsystem.DESCRIPTOR.values_by_name
    }
    assert rest.endswith(":")


def test_events_field_filter(run: Run) -> None:
    result = run(
        "--sim", "tail", "events", "--json", "--once", "--kind", "diagnostics", "-f", "diagnostics"
    )
    assert result.exit_code == 0, result.stderr
    (event,) = ndjson(result.stdout)
    assert list(event) == ["diagnostics", "protocol", "received_us"]
    assert isinstance(event["diagnostics"], dict) and "onnx_avg_ms" in event["diagnostics"]


def test_unknown_event_kind_is_a_usage_error(run: Run) -> None:
    result = run("--sim", "tail", "events", "--kind", "warning")
    assert result.exit_code == 2
    assert "warning" in result.stderr


@pytest.mark.parametrize(
    ("settings", "message"),
    [
        (("bogus=1",), "--sim-set wants KEY=VALUE with KEY one of: seed, "),
        (("time_scale=fast",), "--sim-set time_scale: cannot read 'fast' as float"),
        (("time_scale=0",), "--sim-set: time_scale must be within 0.001..1000, got 0.0"),
        (("telemetry_hz=inf",), "--sim-set: telemetry_hz must be within 0.1..1000, got inf"),
        (("stale_fw_ms=5000000000",), "--sim-set: stale_fw_ms must be within 0..3600000"),
    ],
)
def test_bad_sim_settings_are_one_line(run: Run, settings: tuple[str, ...], message: str) -> None:
    args = [arg for setting in settings for arg in ("--sim-set", setting)]
    result = run("--sim", *args, "tail", "telemetry", "--once")
    assert result.exit_code == 2
    assert result.stderr.startswith(f"asimov: error: {message}")
    assert result.stderr.count("\n") == 1


def test_undecodable_frames_are_skipped_and_reported(run: Run) -> None:
    result = run(
        *FAST, "--sim-set", "corrupt_fraction=0.5", "tail", "telemetry", "--json", "--count", "20"
    )
    assert result.exit_code == 0, result.stderr
    assert len(ndjson(result.stdout)) == 20
    warning = result.stderr.splitlines()[-1]
    assert warning.startswith("asimov: warning: skipped ")
    assert "undecodable telemetry payload(s) (last: malformed EdgeTelemetry" in warning


def test_only_undecodable_frames_is_no_telemetry_and_says_why(run: Run) -> None:
    result = run(*FAST, "--sim-set", "corrupt_fraction=1", "tail", "telemetry", "--timeout", "1")
    assert result.exit_code == 3
    assert result.stdout == ""
    error = result.stderr.splitlines()[-1]
    assert error.startswith("asimov: error: no telemetry within 1 s; ")
    assert "could not be decoded" in error
