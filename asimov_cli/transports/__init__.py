"""Transport implementations: in-process (the built-in simulator) and LiveKit."""
