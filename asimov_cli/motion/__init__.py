"""Motion on top of the session: walking, trajectory files and their plans, and streaming them.

Everything here is below the commands (no typer, rich or textual) so the verbs
and the dashboard share one set of limits, checks and safety paths.
"""
