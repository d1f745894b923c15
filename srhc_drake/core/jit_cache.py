"""A checksum manifest of numba's on-disk cache, so that a damaged cache is cleared and rebuilt.

Numba loads a cached kernel without checking it: one flipped bit in a ``*.nbc`` file (the machine
code, pickled) gave a ``UnicodeDecodeError`` or an abort of the whole process with
"LLVM ERROR: Invalid data"; garbage in a ``*.nbi`` index gave an ``UnpicklingError`` (issue 25,
item 10). An abort cannot be caught, so the files are checked before numba reads them:

* :func:`record` (at the exit of every process that imported :mod:`srhc_drake.core.jit`) writes
  ``MANIFEST`` in the cache directory, the SHA-256 of every ``*.nbi`` / ``*.nbc`` file below it
  (merged with the manifest already there, written atomically: several processes may share a
  cache);
* :func:`verify` (at the import of :mod:`srhc_drake.core.jit`, before any kernel is loaded)
  compares every file listed there with its recorded hash; on any difference, or a file it cannot
  read, it removes the cache files and the manifest, prints one line on stderr, and numba compiles
  the kernels again on their first call.

A file that numba writes after the manifest (a new specialization) is checked from the next exit
on. The hash guards against accidents (bit rot, a truncated or overwritten file), not against
someone who can write to the cache directory.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import uuid
from pathlib import Path

__all__ = [
    "clear",
    "damaged",
    "MANIFEST",
    "record",
    "verify",
]

MANIFEST = "srhc-cache-manifest.json"
_SUFFIXES = (".nbi", ".nbc")


def _files(root: Path) -> list[Path]:
    return sorted(p for p in root.rglob("*") if p.suffix in _SUFFIXES and p.is_file())


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _load(root: Path) -> dict:
    try:
        doc = json.loads((root / MANIFEST).read_text())
    except (OSError, ValueError):
        return {}
    return doc if isinstance(doc, dict) else {}


def damaged(root: str | os.PathLike) -> str | None:
    """The first cache file under ``root`` whose content differs from its recorded hash (relative
    path), or the manifest itself when it is unreadable; None when all agree."""
    root = Path(root)
    man = root / MANIFEST
    if not man.exists():
        return None
    try:  # unreadable or not a mapping: damaged; an empty mapping (no kernel cached yet) is not
        doc = json.loads(man.read_text())
    except (OSError, ValueError):
        return MANIFEST
    if not isinstance(doc, dict):
        return MANIFEST
    for rel, want in sorted(doc.items()):
        p = root / rel
        if not p.exists():
            continue  # removed by numba or a user: nothing to load
        try:
            if _sha(p) != want:
                return rel
        except OSError:
            return rel
    return None


def clear(root: str | os.PathLike) -> None:
    """Remove the cache files and the manifest under ``root``."""
    root = Path(root)
    for p in _files(root):
        p.unlink(missing_ok=True)
    (root / MANIFEST).unlink(missing_ok=True)


def verify(root: str | os.PathLike) -> bool:
    """Check the cache under ``root`` (module docstring); clear it with one line on stderr when
    damaged. Returns True when it was cleared."""
    try:
        bad = damaged(root)
        if bad is None:
            return False
        clear(root)
    except OSError:
        return False
    print(
        f"srhc: warning: the numba cache in {root} was damaged ({bad}); cleared, the kernels "
        "are compiled again",
        file=sys.stderr,
    )
    return True


def record(root: str | os.PathLike) -> None:
    """Write the manifest of the cache files under ``root`` (merged with the one there)."""
    root = Path(root)
    if not root.is_dir():
        return
    try:
        doc = _load(root)
        for p in _files(root):
            doc[str(p.relative_to(root))] = _sha(p)
        tmp = root / f".{MANIFEST}.{os.getpid()}-{uuid.uuid4().hex[:8]}"
        tmp.write_text(json.dumps(doc, sort_keys=True))
        os.replace(tmp, root / MANIFEST)
    except OSError:  # a read-only or vanished cache: nothing to record
        pass
