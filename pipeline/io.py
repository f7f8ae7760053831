"""Output files: atomic writes, the one JSON conversion (:func:`json_safe`) and provenance.

Every output goes to a temporary file in the same folder, then is renamed: a reader (or a resumed
batch) therefore sees either the old file or the complete new one, never a truncated one, whatever
moment the process is killed at. Imports no other ``pipeline`` module.
"""

from __future__ import annotations

import datetime
import json
import math
import os
import platform
import sys
import tempfile
from collections.abc import Mapping
from importlib import metadata
from pathlib import Path

import numpy as np

REPORT_JSON = "report.json"
REPORT_HTML = "report.html"
VERSIONED_PACKAGES = ("flightworthy", "numpy", "scipy", "matplotlib", "jsbsim", "casadi")


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (fsync, then rename over the target)."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        os.chmod(tmp_name, 0o666 & ~_umask())  # mkstemp makes 0600; outputs are ordinary files
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp_name, target)
    except BaseException:
        if os.path.exists(tmp_name):
            os.unlink(tmp_name)
        raise
    return target


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    return write_bytes_atomic(path, text.encode("utf-8"))


def write_json_atomic(path: str | os.PathLike, payload) -> Path:
    """Write ``payload`` as indented JSON, refusing NaN and infinities (``allow_nan=False``)."""
    return write_text_atomic(path, json.dumps(payload, indent=2, allow_nan=False) + "\n")


def write_report_files(directory: str | os.PathLike, report: Mapping, page: str) -> dict[str, Path]:
    """The one writer of a flyability report: ``report.html``, then ``report.json`` LAST.

    ``report.json`` is the completion marker a resumed batch looks for, so it is never newer than
    its page. The report is made JSON-safe (:func:`json_safe`) on the way.
    """
    folder = Path(directory)
    html_path = write_text_atomic(folder / REPORT_HTML, page)
    json_path = write_json_atomic(folder / REPORT_JSON, json_safe(report))
    return {"json": json_path, "html": html_path}


def json_safe(value):
    """Plain JSON types; non-finite floats become None (files are written with ``allow_nan=False``)."""
    if isinstance(value, Mapping):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if value is None or isinstance(value, str):
        return value
    if hasattr(value, "value") and isinstance(value.value, str):  # enums such as Termination
        return value.value
    return str(value)


def provenance(scenario=None) -> dict:
    """Versions, interpreter, platform, time and the scenario's name, source and resolved settings."""
    versions = {}
    for name in VERSIONED_PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    out = {
        "versions": versions,
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "created_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    }
    if scenario is not None:
        out["scenario"] = {"name": getattr(scenario, "name", None), "source": getattr(scenario, "source", None)}
        to_dict = getattr(scenario, "to_dict", None)
        out["settings"] = to_dict() if callable(to_dict) else None
    return out
