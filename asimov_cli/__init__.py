"""asimov-cli: command-line teleop and inspection for the Asimov humanoid robot."""

__version__ = "0.1.0"
