"""The simulated robot's gravity follows its pose: the client's arming rule agrees with its own."""

from __future__ import annotations

import pytest

from asimov_cli.model.arming import ARM_GRAVITY_Z, ArmingWatch, gravity_z
from asimov_cli.model.modes import RobotMode, mode_from_control
from asimov_cli.sim import SimConfig, SimRobot
from asimov_cli.wire.protocols import WireProtocol

CLOCK_US = 1_700_000_000_000_000


def sim(**knobs: object) -> SimRobot:
    return SimRobot(SimConfig(**knobs), clock_us=lambda: CLOCK_US)  # type: ignore[arg-type]


@pytest.mark.parametrize("protocol", [WireProtocol.CLOUD, WireProtocol.SDK])
def test_standing_upright_reports_gravity_straight_down(protocol: WireProtocol) -> None:
    robot = sim(protocol=protocol)
    robot.step(0.1)
    if protocol is WireProtocol.SDK:
        gravity = list(robot.make_state().projected_gravity)
    else:
        gravity = list(robot.make_telemetry().imu_gravity)
    z = gravity_z(gravity)
    assert z is not None and z == pytest.approx(-1.0, abs=0.01)


def test_lying_in_damp_reports_gravity_far_from_upright() -> None:
    robot = sim(start_mode="DAMP")
    robot.step(0.1)
    z = gravity_z(robot.make_telemetry().imu_gravity)
    assert z is not None and z > -0.2


def test_a_lean_holds_its_tilt_and_the_robot_never_arms() -> None:
    robot = sim(lean_deg=40.0, protocol=WireProtocol.SDK)
    watch = ArmingWatch()
    for i in range(30):
        robot.step(0.1)
        state = robot.make_state()
        assert mode_from_control(state.current_mode) is RobotMode.STAND
        watch.observe(i * 0.1, gravity_z(state.projected_gravity), RobotMode.STAND)
    z = gravity_z(robot.make_state().projected_gravity)
    assert z is not None and -0.80 < z < -0.73  # cos 40° = 0.766
    assert not robot.armed and watch.armed is False


def test_a_small_lean_still_arms_as_the_client_sees_it() -> None:
    robot = sim(lean_deg=10.0, armed=False)
    watch = ArmingWatch()
    for i in range(10):
        robot.step(0.1)
        message = robot.make_telemetry()
        z = gravity_z(message.imu_gravity)
        assert z is not None and z < ARM_GRAVITY_Z
        watch.observe(i * 0.1, z, RobotMode.STAND)
    assert robot.armed and watch.armed is True


def test_lean_is_checked() -> None:
    with pytest.raises(ValueError, match=r"lean_deg must be within 0\.\.60"):
        SimConfig(lean_deg=90.0)
