"""Errors a user can meet, each with the exit code the CLI gives it.

Exit codes follow the vendor CLI: 1 error, 2 usage or bad input, 3 not
reached (a mode never reported, no robot found), 4 cancelled, 130 interrupted.
"""

from __future__ import annotations

import signal


class AsimovError(Exception):
    """Base of every error shown to the user as one line on stderr."""

    exit_code = 1
    quiet = False  # True: the command already told the user; only the exit code is left


class UsageError(AsimovError):
    """Bad input or options; nothing was sent to the robot."""

    exit_code = 2


class LinkError(AsimovError):
    """The link to the robot could not be made or was lost."""


class ServerUnreachable(LinkError):
    """The LiveKit server did not answer at its URL within the connect timeout."""


class AuthError(LinkError):
    """The token was rejected or lacks a grant this command needs."""


class RobotNotFound(LinkError):
    """No robot appeared in the room within the discovery timeout."""

    exit_code = 3


class RobotLeft(LinkError):
    """The robot left the room and did not come back."""


class RobotUnreachable(LinkError):
    """The robot's version endpoint did not answer: no connection, no answer in time, not 200."""

    exit_code = 3


class LaneBusy(LinkError):
    """Another process on this machine holds the port a lane receives on (UDP state)."""

    exit_code = 3


class NotReached(AsimovError):
    """A state the command waited for was never reported (e.g. a mode)."""

    exit_code = 3


class UnsupportedRobot(NotReached):
    """The robot's version answer is malformed, too long, or names a robot asimov refuses."""


class Cancelled(AsimovError):
    """The user declined a confirmation."""

    exit_code = 4


class StoppedByPeer(AsimovError):
    """Another asimov client in the room asked every motion to stop (`asimov stop`)."""

    exit_code = 4


class RobotWentLimp(AsimovError):
    """The robot reported DAMP in the middle of a motion (a fall, a fault, a timeout)."""


class LinkInterrupted(LinkError):
    """The link dropped or went stale during a motion; the motion ended and is not resumed."""


class Interrupted(AsimovError):
    """A signal ended a command after its cleanup ran; exit 128 + the signal (130 for Ctrl-C)."""

    quiet = True

    def __init__(self, signum: int) -> None:
        self.signum = signum
        self.exit_code = 128 + signum
        super().__init__(f"interrupted by {signal.Signals(signum).name}")


class RecordingFailed(AsimovError):
    """A recording could not be written (an unwritable path, a full disk); motion was stopped."""


class BadRecording(UsageError):
    """A file given to --replay is not a readable asimov recording (not MCAP, truncated...)."""


class ReadOnlySource(UsageError):
    """A command was asked of a source that cannot take one (a recording); nothing was sent."""


class ObserveOnly(AsimovError):
    """The credential has the observe role: it watches, and a command was refused unsent."""

    exit_code = 3


class NoCamera(NotReached):
    """The robot published no video track (or none sent a frame) within the wait."""


class NoMicrophone(NotReached):
    """The robot published no audio track within the wait."""


class AudioFormatChanged(AsimovError):
    """The microphone's rate or channels changed mid-recording; the file keeps what came before."""
