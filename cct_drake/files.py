"""A file's identity: the SHA-256 of its bytes, read once per version of the file.

A checkpoint, a map or a file of recorded executions is named in a config by its path only;
its hash is what a calibration or a stored run records, so that an edited file at the same
path does not pass for the one they were made with.
"""

from __future__ import annotations

import hashlib
from functools import lru_cache
from pathlib import Path


def file_key(path: str) -> tuple:
    """A file's path with its modification time and size: a cache key that a rewritten file
    (a retrained checkpoint) does not match."""
    stat = Path(path).stat()
    return path, stat.st_mtime_ns, stat.st_size


def file_sha256(path: str) -> str:
    """SHA-256 of a file's bytes, read once per version of the file."""
    return _sha256(*file_key(path))


@lru_cache(maxsize=8)
def _sha256(path: str, mtime_ns: int, size: int) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()
