"""``python -m parasafe``: the command line (the bridge starts its processes so)."""

from parasafe.cli import app

app()
