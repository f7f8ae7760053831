"""Real PX4 ULog files written byte by byte from the ULog specification (docs.px4.io, "ULog File Format").

Header (magic ``ULog\\x01\\x12\\x35``, version 1, start timestamp), the flag-bits message ``B``, one
format ``F`` and subscription ``A`` per topic, then the data messages ``D`` of every topic in time
order; every message is ``uint16 size, uint8 type, payload``, little endian, packed.
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

MAGIC = b"ULog\x01\x12\x35"
CODES = {"uint64_t": "Q", "double": "d", "float": "f", "int32_t": "i", "uint8_t": "B", "bool": "?"}
GLOBAL_FIELDS = (("uint64_t", "timestamp"), ("double", "lat"), ("double", "lon"), ("float", "alt"),
                 ("float", "vel_n"), ("float", "vel_e"), ("float", "vel_d"))


def _message(kind: bytes, payload: bytes) -> bytes:
    return struct.pack("<HB", len(payload), kind[0]) + payload


def write_ulog(path: Path, topics: dict, *, start_s: float = 0.0) -> Path:
    """``topics``: name -> (fields ``[(c type, name), ...]`` starting with ``("uint64_t", "timestamp")``, rows of
    values with the time stamp in seconds first); written as one ULog with its header at ``start_s``."""
    out = bytearray(MAGIC + bytes([1]) + struct.pack("<Q", int(round(start_s * 1e6))))
    out += _message(b"B", bytes(8) + bytes(8) + struct.pack("<3Q", 0, 0, 0))
    for name, (fields, _) in topics.items():  # the definitions section: every format first
        out += _message(b"F", f"{name}:{''.join(f'{ctype} {field};' for ctype, field in fields)}".encode("ascii"))
    data = []
    for msg_id, (name, (fields, rows)) in enumerate(topics.items()):  # the data section starts with the subscriptions
        out += _message(b"A", struct.pack("<BH", 0, msg_id) + name.encode("ascii"))
        layout = "<H" + "".join(CODES[ctype] for ctype, _ in fields)
        for row in rows:
            t_us = int(round(row[0] * 1e6))
            values = [t_us, *(bool(v) if ctype == "bool" else (int(v) if CODES[ctype] in "QiB" else float(v))
                              for (ctype, _), v in zip(fields[1:], row[1:]))]
            data.append((t_us, msg_id, struct.pack(layout, msg_id, *values)))
    for _, _, payload in sorted(data, key=lambda item: (item[0], item[1])):
        out += _message(b"D", payload)
    path.write_bytes(bytes(out))
    return path


def write_global_position_ulog(path: Path, t_s, lat_deg, lon_deg, alt_m, vel_ned_mps=None, *, start_s: float = 0.0,
                               land=None) -> Path:
    """``vehicle_global_position`` samples at times ``t_s`` (s) as a ULog at ``path`` (with ``vel_n``, ``vel_e``,
    ``vel_d`` when ``vel_ned_mps`` is given, as PX4 before v1.14 logged them); ``land``: optional
    ``vehicle_land_detected`` messages ``[(t_s, landed), ...]``."""
    n = len(t_s)
    fields = GLOBAL_FIELDS if vel_ned_mps is not None else GLOBAL_FIELDS[:4]  # PX4 v1.14 on: no velocity
    vel = np.asarray(vel_ned_mps, dtype=float) if vel_ned_mps is not None else np.zeros((n, 0))
    rows = [(t_s[k], lat_deg[k], lon_deg[k], alt_m[k], *vel[k]) for k in range(n)]
    topics = {"vehicle_global_position": (fields, rows)}
    if land is not None:
        topics["vehicle_land_detected"] = ((("uint64_t", "timestamp"), ("bool", "landed")), list(land))
    return write_ulog(path, topics, start_s=start_s)
