"""The soft speed limits a user may raise, as options shared by every verb that drives.

`walk` and `dashboard` take the same three flags with the same help; the
numbers come from asimov_cli.motion.limits and are checked by
`SoftLimits.from_options`.
"""

from __future__ import annotations

from typing import Annotated

import typer

from asimov_cli.motion import limits

LIMITS = "Soft limits"

MaxVx = Annotated[
    float | None,
    typer.Option(
        "--max-vx",
        metavar="M/S",
        help=f"Soft limit for |vx| (default {limits.SDK_CAP_VX:g}, the maker's SDK cap; "
        f"at most {limits.WIRE_VX:g}).",
        rich_help_panel=LIMITS,
    ),
]
MaxVy = Annotated[
    float | None,
    typer.Option(
        "--max-vy",
        metavar="M/S",
        help=f"Soft limit for |vy| (default {limits.SDK_CAP_VY:g}; at most {limits.WIRE_VY:g}).",
        rich_help_panel=LIMITS,
    ),
]
MaxVyaw = Annotated[
    float | None,
    typer.Option(
        "--max-vyaw",
        metavar="RAD/S",
        help=f"Soft limit for |vyaw| (default {limits.SDK_CAP_VYAW:g}; "
        f"at most {limits.WIRE_VYAW:g}).",
        rich_help_panel=LIMITS,
    ),
]
