"""Sub-commands of the ``fleetwatch`` CLI, one module each with ``register(subparsers)``."""
