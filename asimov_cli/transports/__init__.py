"""Transport implementations: in-process (the simulator), a recording, UDP, hybrid, LiveKit."""
