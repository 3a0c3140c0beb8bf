"""Allow ``python -m fleetwatch``: the same entry point as the ``fleetwatch`` command."""

from fleetwatch.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
