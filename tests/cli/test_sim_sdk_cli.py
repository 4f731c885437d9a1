"""`--sim` speaking the SDK protocol: how it is chosen, and what the robot got over the link.

What the robot received is read from its own record of the bytes, decoded
with the maker's classes.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from asimov_protocol.v1 import asimov_command_pb2 as maker_cmd
from asimov_protocol.v1 import asimov_common_pb2 as maker_common
from cli_helpers import Run

from asimov_cli import __version__
from asimov_cli.sim import SimRobot
from asimov_cli.wire.protocols import WireProtocol

SDK = ("--sim", "--sim-set", "protocol=sdk", "--sim-set", "telemetry_hz=50")


def received(robot: SimRobot) -> list[maker_cmd.RobotCommand]:
    return [maker_cmd.RobotCommand.FromString(c.payload) for c in robot.commands]


def test_stand_reaches_an_sdk_robot_as_the_mode_alone(run: Run, sim_robots: list[SimRobot]) -> None:
    result = run(*SDK, "--sim-set", "start_mode=DAMP", "stand", "--no-wait")
    assert result.exit_code == 0, result.stderr
    (robot,) = sim_robots
    assert robot.config.protocol is WireProtocol.SDK
    (record,) = robot.commands
    assert record.applied and not record.rejection and record.path == "reliable"
    (cmd,) = received(robot)
    assert maker_common.ControlMode.Name(cmd.mode) == "CONTROL_MODE_STAND"
    assert cmd.WhichOneof("command_data") is None and not cmd.HasField("eol")
    assert (cmd.protocol_version, cmd.firmware_epoch_id) == (1, robot.firmware_epoch_id)


def test_walk_streams_on_the_lossy_track_and_stops_reliably(
    run: Run, sim_robots: list[SimRobot]
) -> None:
    result = run(*SDK, "walk", "--vx", "0.2", "--duration", "0.5")
    assert result.exit_code == 0, result.stderr
    (robot,) = sim_robots
    paths = [(c.path, c.command.policy.vx) for c in robot.commands]  # type: ignore[union-attr]
    assert all(path == "lossy" for path, vx in paths[:-1]) and len(paths) >= 3
    assert paths[-1] == ("reliable", 0.0)
    assert all(c.applied for c in robot.commands)


def test_without_the_commands_track_everything_goes_reliably(
    run: Run, sim_robots: list[SimRobot]
) -> None:
    result = run(*SDK, "--sim-set", "commands_track=0", "walk", "--vx", "0.2", "--duration", "0.3")
    assert result.exit_code == 0, result.stderr
    assert {c.path for c in sim_robots[0].commands} == {"reliable"}


def test_diag_shows_the_robots_answer_to_get_system_info(run: Run) -> None:
    result = run(*SDK, "diag", "--json")
    assert result.exit_code == 0, result.stderr
    info = json.loads(result.stdout)["system_info"]
    assert info == {
        "robot_model": "asimov_1",
        "robot_os_version": "0.2.3",
        "simulated": "true",  # the robot's non-string values are kept as their JSON
        "simulator": f"asimov-cli {__version__}",
    }


def test_diag_says_the_robot_is_simulated(run: Run) -> None:
    result = run(*SDK, "diag", "--window", "0.2")
    assert result.exit_code == 0, result.stderr
    lines = [" ".join(line.split()) for line in result.stdout.splitlines()]
    assert "model asimov_1" in lines and "OS version 0.2.3" in lines
    assert f"simulated yes (asimov-cli {__version__})" in lines


def test_a_restart_releases_a_walk(run: Run, sim_robots: list[SimRobot]) -> None:
    result = run(*SDK, "--sim-set", "restart_after_s=0.8", "walk", "--vx", "0.2", "--duration", "5")
    assert result.exit_code == 1
    assert "robot restarted" in result.stderr
    assert sim_robots[0].restarts == 1


def test_root_protocol_picks_the_sim_protocol(run: Run, sim_robots: list[SimRobot]) -> None:
    result = run("--sim", "--protocol", "sdk", "stand", "--no-wait")
    assert result.exit_code == 0, result.stderr
    assert sim_robots[0].config.protocol is WireProtocol.SDK


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ("--sim", "--protocol", "cloud", "--sim-set", "protocol=sdk"),
            "asimov: error: --protocol cloud but --sim-set protocol=sdk",
        ),
        (
            ("--sim", "--sim-set", "protocol=bogus"),
            "asimov: error: --sim-set protocol: cannot read",
        ),
        (("--sim", "--sim-set", "firmware_epoch=0"), "asimov: error: --sim-set: firmware_epoch"),
        (
            ("--sim", "--sim-set", "restart_after_s=-1"),
            "asimov: error: --sim-set: restart_after_s must be",
        ),
    ],
)
def test_bad_sdk_sim_settings_are_one_line_and_exit_2(
    run: Run, args: tuple[str, ...], message: str
) -> None:
    result = run(*args, "stand", "--no-wait")
    assert result.exit_code == 2
    assert result.stderr.startswith(message), result.stderr
    assert len(result.stderr.splitlines()) == 1


def test_asimov_sim_refuses_an_unknown_protocol(run: Run) -> None:
    result = run("sim", "--url", "ws://127.0.0.1:9", "--token", "a.b.c", "--protocol", "auto")
    assert result.exit_code == 2
    assert (
        result.stderr
        == "asimov: error: --protocol must be cloud or sdk for the robot, got 'auto'\n"
    )


EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.mark.parametrize(
    ("args", "says"),
    [
        ((str(EXAMPLES / "wave.json"), "--upper-only"), "no upper-body-only trajectories"),
        (("--id", "wave"), "no stored trajectories"),
    ],
)
def test_what_the_sdk_protocol_cannot_carry_is_refused_before_anything_is_sent(
    run: Run, sim_robots: list[SimRobot], args: tuple[str, ...], says: str
) -> None:
    result = run(*SDK, "play-trajectory", *args)
    assert result.exit_code == 2
    (line,) = result.stderr.splitlines()
    assert line.startswith("asimov: error: the SDK protocol has ") and says in line
    assert [robot.commands for robot in sim_robots] == [[]]  # not even a STAND


def test_a_trajectory_from_damp_is_refused_for_an_sdk_robot(
    run: Run, sim_robots: list[SimRobot]
) -> None:
    damp = ("--sim-set", "start_mode=DAMP", "--sim-set", "armed=false")
    result = run(*SDK, *damp, "play-trajectory", str(EXAMPLES / "wave.json"), "--from-damp")
    assert result.exit_code == 3
    assert "drops trajectory targets in DAMP" in result.stderr
    assert [robot.commands for robot in sim_robots] == [[]]
