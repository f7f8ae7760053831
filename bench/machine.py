"""What the machine itself was doing during a benchmark: the hypervisor's CPU steal (Linux only), the load.

On a shared virtual machine other guests take CPU time from ours ("steal"); a benchmark that
reports it lets a reader tell a slow run of the code from a run on a busy host.
"""

from __future__ import annotations

import os


def load_average() -> list[float]:
    """The 1, 5 and 15 minute load averages now (empty where the system has none)."""
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except (AttributeError, OSError):
        return []


def cpu_ticks() -> list[int] | None:
    """The machine's CPU time counters (Linux ``/proc/stat``: user, nice, system, idle, iowait, irq, softirq, steal)."""
    try:
        with open("/proc/stat") as stat:
            return [int(v) for v in stat.readline().split()[1:9]]
    except (OSError, ValueError):
        return None


def steal_share(before: list[int] | None, after: list[int] | None) -> float | None:
    """Share of the machine's CPU time that the hypervisor gave to other guests (steal) between two readings.

    Over all cores, idle time included: for a one-core benchmark on an otherwise idle machine
    the steal on its own core is up to ``cores`` times larger.
    """
    if before is None or after is None or len(before) < 8 or len(after) < 8:
        return None
    delta = [b - a for a, b in zip(before, after)]
    return delta[7] / sum(delta) if sum(delta) > 0 else None


def steal_text(share: float | None) -> str:
    """The share as a table cell: a whole percentage, or n/a off Linux."""
    return "n/a" if share is None else f"{100 * share:.0f} %"
