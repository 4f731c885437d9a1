"""LiveKit access tokens: minting them, a default identity, and checking one before use.

A token is checked locally (its claims decoded, not verified: only the server
holds the secret) so that a token that cannot work fails with a clear reason
before any connection is tried. The server still has the last word.
"""

from __future__ import annotations

import base64
import binascii
import getpass
import json
import secrets
import socket
import time
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from datetime import timedelta

from asimov_cli.session.errors import AuthError

TOKEN_TTL = timedelta(hours=6)


def default_identity() -> str:
    """`asimov-<user>@<host>-<6 hex>`: names this client in the room, unique per run."""
    try:
        user = getpass.getuser()
    except (KeyError, OSError):
        user = "user"
    host = socket.gethostname().split(".")[0] or "host"
    return f"asimov-{user}@{host}-{secrets.token_hex(3)}"


def mint_token(
    api_key: str,
    api_secret: str,
    room: str,
    identity: str,
    *,
    robot: bool = False,
    attributes: Mapping[str, str] | None = None,
    ttl: timedelta = TOKEN_TTL,
    can_publish_data: bool = True,
    can_publish: bool | None = None,
) -> str:
    """A signed token to join `room` as `identity`: data, subscribe, and media tracks.

    `attributes` are the participant attributes it joins with (a robot's
    asimov.commands_track): set by the token, they are there from the join on.
    `can_publish_data=False` makes a watcher's token: it subscribes, but cannot
    send data packets or call RPCs (a manager's observe role).
    `can_publish` (media tracks: the robot's camera and microphone, a client's
    speaker) defaults to what the token may send: a robot's, or a client's
    that may command it (a control role), never a watcher's.
    """
    from livekit import api

    grants = api.VideoGrants(
        room_join=True,
        room=room,
        can_publish=(robot or can_publish_data) if can_publish is None else can_publish,
        can_publish_data=can_publish_data,
        can_subscribe=True,
    )
    token = api.AccessToken(api_key, api_secret).with_identity(identity).with_grants(grants)
    if attributes:
        token = token.with_attributes(dict(attributes))
    with warnings.catch_warnings():
        # PyJWT warns about HMAC keys under 32 bytes; `livekit-server --dev`'s
        # secret is 6. Whether a secret is strong enough is the server's call.
        warnings.filterwarnings("ignore", message="The HMAC key is")
        return token.with_ttl(ttl).to_jwt()


@dataclass(frozen=True, slots=True)
class TokenClaims:
    """What a token says about itself (read without verifying the signature)."""

    identity: str
    room: str
    room_join: bool
    can_publish_data: bool
    can_subscribe: bool
    expires_at: int | None  # seconds since the epoch
    can_publish: bool = True  # media tracks (the speaker)


def read_claims(token: str) -> TokenClaims:
    """Decode a LiveKit JWT's claims; AuthError if it is not one."""
    parts = token.strip().split(".")
    if len(parts) != 3:
        raise AuthError("the LiveKit token is not a JWT (expected three dot-separated parts)")
    body = parts[1] + "=" * (-len(parts[1]) % 4)
    try:
        claims = json.loads(base64.urlsafe_b64decode(body))
    except (binascii.Error, ValueError) as exc:
        raise AuthError(f"the LiveKit token's claims cannot be read: {exc}") from None
    if not isinstance(claims, dict):
        raise AuthError("the LiveKit token's claims are not a JSON object")
    video = claims.get("video")
    video = video if isinstance(video, dict) else {}
    exp = claims.get("exp")
    return TokenClaims(
        identity=str(claims.get("sub") or ""),
        room=str(video.get("room") or ""),
        room_join=video.get("roomJoin") is True,
        # LiveKit treats an absent publish/subscribe grant as allowed.
        can_publish_data=video.get("canPublishData", True) is not False,
        can_subscribe=video.get("canSubscribe", True) is not False,
        expires_at=exp if isinstance(exp, int) else None,
        can_publish=video.get("canPublish", True) is not False,
    )


def check_token(token: str, *, needs_subscribe: bool, needs_publish: bool = True) -> TokenClaims:
    """The token's claims, or AuthError naming the grant or field that makes it unusable.

    `needs_publish=False` takes a watch-only token (a manager's observe role).
    """
    claims = read_claims(token)
    if not claims.room_join:
        raise AuthError("the LiveKit token does not grant roomJoin")
    if not claims.room:
        raise AuthError("the LiveKit token names no room (video.room is empty)")
    if not claims.identity:
        raise AuthError("the LiveKit token has no identity (sub is empty)")
    if needs_publish and not claims.can_publish_data:
        raise AuthError(
            f"the LiveKit token for room {claims.room} lacks canPublishData: "
            "commands cannot be sent"
        )
    if needs_subscribe and not claims.can_subscribe:
        raise AuthError(
            f"the LiveKit token for room {claims.room} lacks canSubscribe: telemetry cannot be read"
        )
    if claims.expires_at is not None and claims.expires_at < time.time():
        expired = time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime(claims.expires_at))
        raise AuthError(f"the LiveKit token expired at {expired}")
    return claims
