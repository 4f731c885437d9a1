"""`python -m asimov_cli` runs the same app as the `asimov` console script."""

from asimov_cli.entry import main

main()
