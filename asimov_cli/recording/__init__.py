"""MCAP recordings of a robot session: the writer (a session tap) and the reader (for --replay).

Only this package imports the MCAP libraries (an import-linter contract).
"""
