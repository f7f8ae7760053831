"""Errors the CLI turns into exit codes."""

from __future__ import annotations


class ConfigError(Exception):
    """A usage or configuration error: bad file, key or value. The CLI exits with code 2.

    The message names the file and the key, e.g. ``scenario.toml: [planner] unknown key 'swarm_sise'``.
    """

    def __init__(self, message: str, *, file: str | None = None, key: str | None = None):
        self.file = file
        self.key = key
        prefix = f"{file}: " if file else ""
        super().__init__(prefix + message)
