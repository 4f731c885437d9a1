"""The root `asimov` command: global connection options, `--version`, and the verbs.

Each verb lives in its own module with a `register(app)` function and a row in
asimov_cli.commands.verbs; the root group (asimov_cli.commands.lazy_verbs)
imports a verb's module only when that verb is used, so `asimov --help` loads
none. Verb modules import only typer, rich and the light layers at import time;
the simulator, LiveKit and Textual load inside the command that needs them.
"""

from __future__ import annotations

import sys
import traceback
from collections.abc import Sequence
from typing import Annotated, Any, NoReturn

import typer

from asimov_cli import __version__
from asimov_cli.access.precedence import precedence_text
from asimov_cli.commands import options, output
from asimov_cli.commands.lazy_verbs import LazyVerbGroup
from asimov_cli.session.errors import AsimovError
from asimov_cli.transports.process_exit import exit_process


class _OneLineErrors(LazyVerbGroup):
    """The root group: a usage error is one `asimov: error: ...` line on stderr and exit 2.

    Typer would draw a multi-line box (or click a usage block); an operator
    scanning a terminal, and a script reading stderr, both want one line.
    """

    def main(  # type: ignore[override]
        self,
        args: Sequence[str] | None = None,
        prog_name: str | None = None,
        complete_var: str | None = None,
        standalone_mode: bool = True,
        **extra: Any,
    ) -> Any:
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, standalone_mode, **extra)
        try:
            code = super().main(args, prog_name, complete_var, False, **extra)
        except typer.Abort:
            output.error_line("aborted")
            sys.exit(1)
        except typer.TyperException as error:  # click's usage errors, as Typer vendors them
            if type(error).__name__ == "NoArgsIsHelpError":
                error.show()  # type: ignore[attr-defined]  # `asimov` alone: the help
            else:
                output.error_line(error.format_message())
            sys.exit(error.exit_code)
        sys.exit(code if isinstance(code, int) else 0)


app = typer.Typer(
    name="asimov",
    cls=_OneLineErrors,
    help="Teleop and inspect the Asimov humanoid robot over LiveKit, or a built-in simulator.\n\n"
    "\b\nWhere the robot comes from, first match wins (nothing is merged across rows):\n"
    + precedence_text()
    + "\n\nMachine output (--json) goes to stdout, everything else to stderr.",
    epilog="Exit codes: 0 done, 1 error, 2 usage, 3 not reached, 4 cancelled or stopped by "
    "`asimov stop`, 5 critical alert active (alerts), 129/130/143/148 ended by "
    "SIGHUP/Ctrl-C/SIGTERM/Ctrl-Z (after the robot was stopped), 141 output closed early.",
    rich_markup_mode="rich",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _show_version(value: bool) -> None:
    if value:
        typer.echo(f"asimov {__version__}")
        raise typer.Exit()


@app.callback()
def root(
    ctx: typer.Context,
    sim: options.Sim = False,
    url: options.Url = None,
    room: options.Room = None,
    token: options.Token = None,
    api_key: options.ApiKey = None,
    api_secret: options.ApiSecret = None,
    identity: options.Identity = None,
    robot: options.Robot = None,
    manager: options.Manager = None,
    credential: options.Credential = None,
    udp: options.Udp = None,
    mode: options.Mode = None,
    udp_command_port: options.UdpCommandPort = None,
    udp_state_port: options.UdpStatePort = None,
    allow_unsupported_robot: options.AllowUnsupportedRobot = False,
    label: options.Label = None,
    profile: options.Profile = None,
    connect_timeout: options.ConnectTimeout = None,
    discovery_timeout: options.DiscoveryTimeout = None,
    rejoin_timeout: options.RejoinTimeout = None,
    sim_set: options.SimSet = None,
    record: options.Record = None,
    record_camera_fps: options.RecordCameraFps = None,
    no_record_audio: options.NoRecordAudio = False,
    replay: options.Replay = None,
    replay_speed: options.ReplaySpeed = None,
    loop: options.Loop = False,
    protocol: options.ProtocolChoice = None,
    allow_version_skew: options.AllowVersionSkew = False,
    verbose: Annotated[
        int,
        typer.Option(
            "--verbose",
            "-v",
            count=True,
            help="Log more to stderr: -v info (and the LiveKit SDK's log), -vv debug.",
        ),
    ] = 0,
    version: Annotated[
        bool,
        typer.Option(
            "--version",
            "-V",
            is_eager=True,
            callback=_show_version,
            help="Print the version and exit.",
        ),
    ] = False,
) -> None:
    """Teleop and inspect the Asimov humanoid robot."""
    if ctx.resilient_parsing:  # shell completion: no files, no errors
        return
    from asimov_cli.config import ConnectionFlags  # not needed by `asimov --help`

    output.configure_logging(verbose)
    flags = ConnectionFlags(
        sim=sim,
        url=url,
        room=room,
        token=token,
        api_key=api_key,
        api_secret=api_secret,
        identity=identity,
        robot=robot,
        manager=manager,
        credential=credential,
        label=label,
        profile=profile,
        connect_timeout=connect_timeout,
        discovery_timeout=discovery_timeout,
        rejoin_timeout=rejoin_timeout,
        sim_settings=tuple(sim_set or ()),
        replay=replay,
        replay_speed=replay_speed,
        replay_loop=loop,
        record=record,
        record_camera_fps=record_camera_fps,
        record_audio=not no_record_audio,
        protocol=protocol,
        allow_version_skew=allow_version_skew,
        udp=udp,
        mode=mode,
        udp_command_port=udp_command_port,
        udp_state_port=udp_state_port,
        allow_unsupported_robot=allow_unsupported_robot,
    )
    try:
        resolved = options.build_connection_options(flags)
    except AsimovError as error:
        # Raised when a command asks for the options, so `asimov tail --help` still works.
        options.defer_error(ctx, error)
        return
    for warning in resolved.warnings:
        output.warn(warning)
    ctx.obj = resolved


def main() -> NoReturn:
    """The `asimov` console script (and `python -m asimov_cli`)."""
    try:
        with output.user_errors():
            app(prog_name="asimov")
        code = 0
    except typer.Exit as done:
        code = done.exit_code
    except SystemExit as done:
        code = _exit_code(done)
    except Exception:  # a bug: keep its traceback, as the interpreter would print it
        traceback.print_exc()
        code = 1
    exit_process(code)


def _exit_code(done: SystemExit) -> int:
    if done.code is None or isinstance(done.code, int):
        return done.code or 0
    print(done.code, file=sys.stderr)
    return 1
