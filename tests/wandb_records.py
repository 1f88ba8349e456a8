"""Read an offline wandb run file (``run-*.wandb``) back: its name, group, config and logged history.

The file is wandb's record log: a 7-byte header (``:W&B``, magic, version), then LevelDB-log blocks
of 32 KiB whose chunks (4-byte checksum, 2-byte length, 1-byte type: full/first/middle/last) carry
``wandb_internal_pb2.Record`` protobufs. Tests use this to check what a dashboard run really holds.
"""

from __future__ import annotations

import json
import struct
from pathlib import Path

from wandb.proto import wandb_internal_pb2 as pb

_HEADER, _BLOCK, _CHUNK = 7, 32768, 7
_FULL, _FIRST, _MIDDLE, _LAST = 1, 2, 3, 4


def _records(path: Path):
    data = Path(path).read_bytes()
    assert data[:4] == b":W&B", f"{path}: not a wandb record file"
    pos, pending = _HEADER, b""
    while pos + _CHUNK <= len(data):
        left = _BLOCK - pos % _BLOCK
        if left < _CHUNK:  # block trailer padding
            pos += left
            continue
        _, length, kind = struct.unpack("<IHB", data[pos:pos + _CHUNK])
        if kind == 0 and length == 0:
            pos += left
            continue
        body = data[pos + _CHUNK:pos + _CHUNK + length]
        pos += _CHUNK + length
        if kind == _FULL:
            yield pb.Record.FromString(body)
        elif kind == _FIRST:
            pending = body
        elif kind == _MIDDLE:
            pending += body
        elif kind == _LAST:
            yield pb.Record.FromString(pending + body)
            pending = b""


def read_run(path: Path) -> dict:
    """``{"name", "group", "config": {key: value}, "history": {key: [values]}}`` of one run file."""
    out = {"name": None, "group": None, "config": {}, "history": {}}
    for record in _records(path):
        kind = record.WhichOneof("record_type")
        if kind == "run":
            out["name"], out["group"] = record.run.display_name, record.run.run_group
            for item in record.run.config.update:
                out["config"][item.key] = json.loads(item.value_json)
        elif kind == "config":
            for item in record.config.update:
                out["config"][item.key] = json.loads(item.value_json)
        elif kind == "history":
            for item in record.history.item:
                key = item.key or "/".join(item.nested_key)
                out["history"].setdefault(key, []).append(json.loads(item.value_json))
    return out
