"""Which lane a resolved robot is reached on (asimov_cli.access.lanes), and what each refuses."""

from __future__ import annotations

import pytest

from asimov_cli.access.resolve import resolve
from asimov_cli.access.saved_robot import SavedRobot
from asimov_cli.access.store import RobotStore
from asimov_cli.config import ConnectionFlags, ConnectionOptions
from asimov_cli.session.errors import UsageError

HYBRID = SavedRobot(
    name="lab", mode="hybrid", udp_host="192.168.22.32", manager_url="http://192.168.22.32",
    credential="lab-secret",
)  # fmt: skip
BENCH = SavedRobot(name="bench", mode="udp", udp_host="10.0.0.9")
UNSET = SavedRobot(name="unset", udp_host="10.0.0.8", manager_url="http://10.0.0.8",
                   credential="c")  # fmt: skip
STORE = RobotStore(default="lab", robots=(HYBRID, BENCH, UNSET))


def of(
    flags: ConnectionFlags | None = None,
    env: dict[str, str] | None = None,
    store: RobotStore = STORE,
) -> ConnectionOptions:
    return resolve(flags or ConnectionFlags(), env or {}, None, lambda: store)


def lane(options: ConnectionOptions) -> tuple[str, str | None, str | None]:
    return options.mode, options.udp_host, options.manager


def test_an_address_alone_is_the_udp_lane_with_the_edges_ports() -> None:
    options = of(ConnectionFlags(udp="10.0.0.5"))
    assert lane(options) == ("udp", "10.0.0.5", None)
    assert (options.udp_command_port, options.udp_state_port) == (8850, 8851)
    assert options.target == "the robot at 10.0.0.5 over UDP"
    assert lane(of(env={"MENLO_UDP_HOST": "robot.local"})) == ("udp", "robot.local", None)


def test_an_address_with_a_manager_is_hybrid_unless_the_mode_says_otherwise() -> None:
    both = ConnectionFlags(udp="10.0.0.5", manager="10.0.0.5", credential="c")
    assert lane(of(both)) == ("hybrid", "10.0.0.5", "http://10.0.0.5")
    udp = of(ConnectionFlags(udp="10.0.0.5", manager="10.0.0.5", credential="c", mode="udp"))
    assert lane(udp) == ("udp", "10.0.0.5", None)
    assert udp.credential is None  # nothing signs in on the UDP lane alone
    livekit = ConnectionFlags(udp="10.0.0.5", manager="10.0.0.5", credential="c", mode="livekit")
    assert lane(of(livekit)) == ("livekit", None, "http://10.0.0.5")
    env = {"MENLO_UDP_HOST": "10.0.0.5", "MENLO_MANAGER_URL": "10.0.0.5", "MENLO_CREDENTIAL": "c"}
    assert lane(of(env=env)) == ("hybrid", "10.0.0.5", "http://10.0.0.5")
    assert lane(of(env={**env, "MENLO_MODE": "udp"}))[0] == "udp"


def test_a_saved_robot_brings_its_mode_and_the_mode_flag_overrides_it() -> None:
    assert lane(of()) == ("hybrid", "192.168.22.32", "http://192.168.22.32")
    assert lane(of(ConnectionFlags(robot="bench"))) == ("udp", "10.0.0.9", None)
    assert lane(of(ConnectionFlags(robot="unset"))) == ("hybrid", "10.0.0.8", "http://10.0.0.8")
    assert lane(of(ConnectionFlags(robot="lab", mode="udp")))[0] == "udp"
    assert lane(of(ConnectionFlags(robot="lab"), {"MENLO_MODE": "livekit"}))[0] == "livekit"


def test_a_saved_entry_whose_mode_lacks_its_fields_names_the_entry_and_the_field() -> None:
    broken = SavedRobot(name="half", mode="hybrid", udp_host="10.0.0.4")
    with pytest.raises(UsageError, match=r"saved robot half uses mode hybrid, which needs "
                       r"manager_url.*robots add half --manager URL"):  # fmt: skip
        of(ConnectionFlags(robot="half"), store=RobotStore(robots=(broken,)))
    no_host = SavedRobot(name="cloud", mode="udp", manager_url="http://m", credential="c")
    with pytest.raises(UsageError, match="saved robot cloud uses mode udp, which needs udp_host"):
        of(ConnectionFlags(robot="cloud"), store=RobotStore(robots=(no_host,)))
    with pytest.raises(UsageError, match="saved robot bench uses mode hybrid, which needs"):
        of(ConnectionFlags(robot="bench", mode="hybrid"))


def test_a_mode_without_its_parts_is_a_usage_error() -> None:
    livekit = {"LIVEKIT_URL": "ws://x", "LIVEKIT_TOKEN": "t"}
    with pytest.raises(UsageError, match=r"mode udp needs the robot's address.*--udp HOST"):
        of(ConnectionFlags(mode="udp"), livekit)
    with pytest.raises(UsageError, match="mode hybrid needs the robot's manager"):
        of(ConnectionFlags(udp="10.0.0.5", mode="hybrid"))
    with pytest.raises(UsageError, match="mode hybrid needs the robot's address"):
        of(ConnectionFlags(manager="m", credential="c", mode="hybrid"))
    with pytest.raises(UsageError, match="mode livekit needs a manager or a LiveKit room"):
        of(ConnectionFlags(udp="10.0.0.5", mode="livekit"))
    with pytest.raises(UsageError, match="--mode must be one of udp, hybrid, livekit"):
        of(ConnectionFlags(udp="10.0.0.5", mode="lan"))
    with pytest.raises(UsageError, match="MENLO_MODE must be one of"):
        of(ConnectionFlags(udp="10.0.0.5"), {"MENLO_MODE": "UDP!"})


def test_ports_are_checked_and_only_apply_on_the_udp_lane() -> None:
    options = of(ConnectionFlags(udp="10.0.0.5", udp_command_port=9850, udp_state_port=9851))
    assert (options.udp_command_port, options.udp_state_port) == (9850, 9851)
    for bad in (0, 65536, -1):
        with pytest.raises(UsageError, match="--udp-state-port must be a port from 1 to 65535"):
            of(ConnectionFlags(udp="10.0.0.5", udp_state_port=bad))
    livekit = ConnectionFlags(manager="m", credential="c", udp_command_port=9850)
    with pytest.raises(UsageError, match="cannot be used with --udp-command-port"):
        of(livekit)
    with pytest.raises(UsageError, match="cannot be used with --allow-unsupported-robot"):
        of(ConnectionFlags(manager="m", credential="c", allow_unsupported_robot=True))
    allowed = of(ConnectionFlags(udp="10.0.0.5", allow_unsupported_robot=True))
    assert allowed.allow_unsupported_robot


def test_an_address_is_one_row_with_the_manager_and_refused_beside_the_others() -> None:
    with pytest.raises(UsageError, match="--udp and --robot name two ways"):
        of(ConnectionFlags(udp="10.0.0.5", robot="lab"))
    with pytest.raises(UsageError, match="--udp and --url name two ways"):
        of(ConnectionFlags(udp="10.0.0.5", url="ws://x"))
    with pytest.raises(UsageError, match="--room names a LiveKit room; the UDP lane has none"):
        of(ConnectionFlags(udp="10.0.0.5", room="r"))
    # The environment's address is below the flags: --url wins over MENLO_UDP_HOST.
    options = of(ConnectionFlags(url="ws://x", token="t"), {"MENLO_UDP_HOST": "10.0.0.5"})
    assert lane(options) == ("livekit", None, None)


def test_what_is_not_an_address_and_what_the_udp_lane_cannot_speak() -> None:
    for bad in ("10.0.0.5:8850", "robot lab", "", "-robot", "http://10.0.0.5"):
        with pytest.raises(UsageError, match="is not a host name or IPv4 address"):
            of(ConnectionFlags(udp=bad) if bad else ConnectionFlags(), {"MENLO_UDP_HOST": " "})
    with pytest.raises(UsageError, match="speaks the sdk protocol, not cloud"):
        of(ConnectionFlags(udp="10.0.0.5", protocol="cloud"))
    for flags in (ConnectionFlags(sim=True, udp="10.0.0.5"), ConnectionFlags(sim=True, mode="udp")):
        with pytest.raises(UsageError, match=r"--sim cannot be used with --(udp|mode)"):
            of(flags)
