"""The content hash a calibration file carries (`calibration.content_sha256`): an edit after writing
shows as a mismatch when the file is read.

It is the SHA-256 of the document's canonical JSON without that one key: keys sorted, no spaces,
every number as the repr of a float. That last rule keeps the hash of a file that went through
PostgreSQL's JSONB, which rewrites 1e-05 as 0.00001, 1e+20 as an integer and -0.0 as 0.
"""
from __future__ import annotations

import hashlib
import json
import numbers
from typing import Any

HASH_KEY = "content_sha256"


def _canonical(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _canonical(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_canonical(v) for v in value]
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        return float(value) + 0.0  # + 0.0: -0.0 becomes 0.0
    return value


def content_sha256(document: dict[str, Any], block_key: str) -> str:
    """The hash of `document` without `document[block_key][HASH_KEY]`."""
    block = {k: v for k, v in document.get(block_key, {}).items() if k != HASH_KEY}
    unsealed = {**document, block_key: block}
    canonical = json.dumps(_canonical(unsealed), sort_keys=True, separators=(",", ":"), ensure_ascii=False)
    return hashlib.sha256(canonical.encode()).hexdigest()
