"""Subcommands of the ``pinuam`` CLI (one module each, ``register(subparsers)``)."""

__all__: list[str] = []
