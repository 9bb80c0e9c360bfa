"""Content hashes: a calibration file's (so the same file is stored once) and a run file's."""
from __future__ import annotations

import hashlib
import json
from pathlib import Path


def document_sha256(document: dict) -> str:
    """SHA-256 of the document's canonical JSON: the same content gives the same hash whatever
    the key order (PostgreSQL's JSONB does not keep it)."""
    canonical = json.dumps(document, sort_keys=True, separators=(",", ":"), ensure_ascii=False)
    return hashlib.sha256(canonical.encode()).hexdigest()


def file_sha256(path) -> str:
    digest = hashlib.sha256()
    with open(Path(path), "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()
