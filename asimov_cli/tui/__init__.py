"""The live dashboard (Textual): `asimov dashboard`.

`board.Board` folds telemetry and events into the state the dashboard shows
(pure Python over the model); `widgets/` holds one Textual panel per concern,
each a view that re-renders from a Board; `thresholds.py` is the one place the
temperature thresholds live; `dashboard.tcss` lays the panels out.
"""
