"""``python -m planner.cli``: the ``sidplan`` command without its console script (a source tree not installed)."""
from planner.cli import main

main()
