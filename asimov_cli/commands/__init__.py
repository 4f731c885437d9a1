"""The `asimov` command line: one module per verb, the root app in `app`.

Importing this package loads nothing heavy (no LiveKit, no Textual).
"""
