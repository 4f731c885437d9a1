"""`python sim_tap.py OUT ARGS...`: run `asimov ARGS` as the console script does, with a tap.

Every command the `--sim` robot decodes is written to OUT as one JSON line (its
`ReceivedCommand.as_record()`), as it arrives. A test reads what crossed the wire
from a child process this way, even a child that is stopped, or that ends
without the interpreter's teardown.
"""

from __future__ import annotations

import json
import sys
from typing import Any

from asimov_cli.commands import connection
from asimov_cli.entry import main
from asimov_cli.sim import SimRobot


def tap_into(path: str) -> None:
    """Each simulated robot started from now on writes what it receives to `path`."""
    out = open(path, "a", buffering=1)  # noqa: SIM115 (open for the life of the process)

    def observe(robot: SimRobot) -> None:
        handle = robot.handle_command

        def handled(payload: bytes, received_us: int, **kwargs: Any) -> Any:
            record = handle(payload, received_us, **kwargs)
            if record is not None:
                out.write(json.dumps(record.as_record()) + "\n")
            return record

        robot.handle_command = handled  # type: ignore[method-assign]

    connection.SIM_OBSERVERS.append(observe)


if __name__ == "__main__":
    tap_into(sys.argv[1])
    sys.argv = ["asimov", *sys.argv[2:]]
    main()
