"""The cache's exchange format (`meco cache export`, `POST /v1/cache/import`): a versioned JSON document of a
family's entries, each with its plan in the public form, its frequency, whether it is pinned, and a checksum
of the rest. The checksum catches an entry changed after export (a hand edit, a bad copy); what an import
trusts is its own re-validation of every plan in the running twin."""

from __future__ import annotations

import hashlib
import json
from typing import Any

FORMAT = "meco-cache"
VERSION = 1


def digest(entry: dict[str, Any]) -> str:
    """sha256 of the entry without its checksum, as canonical JSON (sorted keys, no spaces)."""
    body = {k: v for k, v in entry.items() if k != "checksum"}
    return hashlib.sha256(json.dumps(body, sort_keys=True, separators=(",", ":")).encode()).hexdigest()
