"""`asimov sim --manager`: the options of the simulated robot's manager, and serving it.

The rules of the endpoint are in `asimov_cli.sim.manager`; this module reads
the flags and the environment, makes the credentials the user did not give,
and hands the server a `Mint` over `mint_token` and the LiveKit key and secret.
"""

from __future__ import annotations

import os
import secrets
import sys
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from dataclasses import dataclass, field
from datetime import timedelta
from typing import TYPE_CHECKING

from asimov_cli.session.errors import AsimovError, UsageError

if TYPE_CHECKING:
    from asimov_cli.sim.manager import Role, SimManager

CONTROL_ENV = "ASIMOV_SIM_CONTROL_CREDENTIAL"
OBSERVE_ENV = "ASIMOV_SIM_OBSERVE_CREDENTIAL"
CONTROL_ID = "ctl1"
OBSERVE_ID = "obs1"
"""The credential ids in the identities the manager forms (`sdk-ctl1-<label>`)."""


@dataclass(frozen=True)
class ManagerPlan:
    """What `--manager` and its options asked for, checked, before anything listens."""

    host: str
    port: int
    api_key: str = field(repr=False)
    api_secret: str = field(repr=False)
    control: str = field(repr=False)
    observe: str = field(repr=False)
    generated: tuple[Role, ...]
    ttl: timedelta


def manager_plan(
    listen: str | None,
    *,
    sfu_url: str,
    api_key: str | None,
    api_secret: str | None,
    control: str | None,
    observe: str | None,
    token_ttl: float | None,
) -> ManagerPlan | None:
    """The manager to serve (None without `--manager`); UsageError for a bad combination."""
    from asimov_cli.sim.manager import default_listen_host, parse_listen
    from asimov_cli.transports.livekit_token import TOKEN_TTL

    if listen is None:
        given = [
            name
            for name, value in (
                ("--control-credential", control),
                ("--observe-credential", observe),
                ("--token-ttl", token_ttl),
            )
            if value is not None
        ]
        if given:
            raise UsageError(f"{given[0]} is for the manager: give --manager [HOST:]PORT too")
        return None
    try:
        host, port = parse_listen(listen, default_listen_host(sfu_url))
    except ValueError as error:
        raise UsageError(f"--manager {error}") from None
    if not (api_key and api_secret):
        raise UsageError(
            "--manager mints tokens: it needs --api-key and --api-secret (not only a --token)"
        )
    generated: list[Role] = []
    control = _credential(control, CONTROL_ENV, "--control-credential", "control", generated)
    observe = _credential(observe, OBSERVE_ENV, "--observe-credential", "observe", generated)
    if secrets.compare_digest(control, observe):
        raise UsageError("the control and observe credentials must differ")
    return ManagerPlan(
        host,
        port,
        api_key,
        api_secret,
        control,
        observe,
        tuple(generated),
        TOKEN_TTL if token_ttl is None else timedelta(seconds=token_ttl),
    )


def _credential(given: str | None, env: str, flag: str, role: Role, generated: list[Role]) -> str:
    value = given if given is not None else os.environ.get(env)
    if value is None or value == "":
        generated.append(role)
        return secrets.token_urlsafe(24)
    if value != value.strip() or any(ch.isspace() or not ch.isprintable() for ch in value):
        raise UsageError(f"{flag} (or {env}) must be printable, without spaces")
    return value


@asynccontextmanager
async def serve_manager(plan: ManagerPlan, *, sfu_url: str, room: str) -> AsyncIterator[SimManager]:
    """Listen as the room's manager for the block; say where, and the credentials made up."""
    from asimov_cli.sim.manager import Credential, SimManager
    from asimov_cli.transports.livekit_token import mint_token

    def mint(identity: str, room: str, *, role: Role) -> str:
        return mint_token(
            plan.api_key,
            plan.api_secret,
            room,
            identity,
            ttl=plan.ttl,
            can_publish_data=role == "control",
            can_publish=role == "control",  # the speaker's audio track
        )

    manager = SimManager(
        sfu_url=sfu_url,
        room=room,
        credentials=(
            Credential(plan.control, CONTROL_ID, "control"),
            Credential(plan.observe, OBSERVE_ID, "observe"),
        ),
        mint=mint,
        log=_log,
    )
    async with manager:
        try:
            host, port = await manager.start(plan.host, plan.port)
        except OSError as error:
            raise AsimovError(
                f"--manager cannot listen on {_hostport(plan.host, plan.port)}: "
                f"{error.strerror or error}"
            ) from None
        _log(
            f"asimov sim: manager at http://{_hostport(host, port)} for room {room} "
            f"(POST /api/livekit/token; it answers url {manager.url}, token TTL "
            f"{plan.ttl.total_seconds():g} s)"
        )
        # The one place a credential is printed: one the user did not give cannot be known
        # any other way. Printed once, at start.
        for role in plan.generated:
            secret = plan.control if role == "control" else plan.observe
            _log(f"asimov sim: manager {role} credential: {secret}")
        yield manager


def _hostport(host: str, port: int) -> str:
    return f"[{host}]:{port}" if ":" in host else f"{host}:{port}"


def _log(line: str) -> None:
    print(line, file=sys.stderr, flush=True)
