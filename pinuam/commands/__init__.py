"""Subcommands of the ``pinuam`` CLI (one module each, ``register(subparsers)``)."""
