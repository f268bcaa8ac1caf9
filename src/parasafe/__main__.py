"""``python -m parasafe``: the command line (the bridge starts its processes so)."""

if __name__ == "__main__":
    from parasafe.cli import app

    app()
