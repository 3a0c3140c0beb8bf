"""Allow ``python -m fleetwatch``: the same entry point as the ``fleetwatch`` command."""

import sys

from fleetwatch.cli import main

if __name__ == "__main__":
    sys.exit(main())
