"""The errors the CLI turns into exit codes, and the one definition of those codes.

Exit codes (README, "Command line"): 0 every verdict FLYABLE (or the command succeeded), 1 some
verdict NOT_FLYABLE, 2 usage or configuration error, 3 some job ERROR, 4 internal error (an
unexpected exception: a bug, or a resource the machine ran out of), 130 interrupted. 1 means
NOT_FLYABLE and nothing else. Imports no other ``pipeline`` module.
"""

from __future__ import annotations

from collections.abc import Iterable

EXIT_OK = 0
EXIT_NOT_FLYABLE = 1
EXIT_USAGE = 2
EXIT_JOB_ERROR = 3
EXIT_INTERNAL = 4
EXIT_INTERRUPTED = 130

EXIT_MEANINGS = {
    EXIT_OK: "every verdict FLYABLE",
    EXIT_NOT_FLYABLE: "some verdict NOT_FLYABLE",
    EXIT_USAGE: "usage or configuration error",
    EXIT_JOB_ERROR: "some job ERROR",
    EXIT_INTERNAL: "internal error",
    EXIT_INTERRUPTED: "interrupted",
}


class ConfigError(Exception):
    """A usage or configuration error: bad file, key or value. The CLI exits with code 2.

    The message names the file and the key, e.g. ``scenario.toml: [planner] unknown key 'swarm_sise'``.
    ``problems`` holds every problem found (a file's errors are reported at once): one line each,
    already prefixed with the file; ``str(error)`` joins them with newlines.
    """

    def __init__(self, message: str, *, file: str | None = None, key: str | None = None,
                 problems: Iterable[str] | None = None):
        self.file = file
        self.key = key
        prefix = f"{file}: " if file else ""
        lines = tuple(problems) if problems is not None else ()
        self.problems = lines or (prefix + message,)
        super().__init__("\n".join(self.problems))


class NoPathFound(Exception):
    """A planner found no path within its budget (its result's ``status`` is ``"no_solution"``,
    ``best_path`` None): nothing is refined or flown. A batch job is then ERROR at stage
    ``planning`` with this message, a command exits with :data:`EXIT_JOB_ERROR`
    (docs/reference-planners.md, "No path found"). ``result`` is the planner's result."""

    def __init__(self, message: str, *, result=None):
        self.result = result
        super().__init__(message)
