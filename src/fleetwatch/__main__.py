"""Allow ``python -m fleetwatch``: the same entry point as the ``fleetwatch`` command."""

import sys

try:
    from fleetwatch.cli import main
except KeyboardInterrupt:  # Ctrl-C while the modules load
    print("fleetwatch: interrupted", file=sys.stderr)
    sys.exit(130)

if __name__ == "__main__":
    raise SystemExit(main())
