"""Keep numba's on-disk kernel cache consistent with the source.

numba's ``cache=True`` invalidates a cached kernel only when *its own* source file
changes.  Our kernels read slot constants from other modules (``vehicles/layout.py``,
``autopilot/layout.py``); after such a change a stale cached kernel would silently use
the old slots.  :func:`refresh` hashes every source file of the kernel packages and, when
the hash differs from the one recorded with the cache, deletes the cached kernels so they
recompile.  It runs once per process, when :mod:`skyloop` is first imported.
"""
from __future__ import annotations

import hashlib
import logging
from pathlib import Path

log = logging.getLogger(__name__)
ROOT = Path(__file__).resolve().parent.parent
KERNEL_PACKAGES = ("vehicles", "autopilot", "sitl")
STAMP = ROOT / "skyloop" / "__pycache__" / "kernels.sha1"


def kernel_sources(root: Path = ROOT) -> list[Path]:
    """Modules that define kernels or the slot constants kernels read."""
    out = []
    for pkg in KERNEL_PACKAGES:
        for path in sorted((root / pkg).rglob("*.py")):
            text = path.read_bytes()
            if b"@njit" in text or path.name == "layout.py":
                out.append(path)
    return out


def source_hash(root: Path = ROOT) -> str:
    h = hashlib.sha1()
    for path in kernel_sources(root):
        h.update(str(path.relative_to(root)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def refresh(root: Path = ROOT) -> bool:
    """Delete cached kernels if any kernel source changed; True if it deleted anything."""
    try:
        digest = source_hash(root)
        if STAMP.is_file() and STAMP.read_text().strip() == digest:
            return False
        removed = 0
        for pkg in KERNEL_PACKAGES:
            for cached in (root / pkg).rglob("__pycache__/*.nb[ic]"):
                cached.unlink(missing_ok=True)
                removed += 1
        STAMP.parent.mkdir(parents=True, exist_ok=True)
        STAMP.write_text(digest)
        log.debug("kernel sources changed: removed %d cached kernels", removed)
        return removed > 0
    except OSError as exc:          # read-only install: numba recompiles into its own dir
        log.debug("kernel cache not refreshed: %s", exc)
        return False


def on_disk(kernel) -> bool:
    """Whether numba's on-disk cache holds compiled code of ``kernel`` (a ``cache=True``
    dispatcher) -- so a first call loads it instead of compiling.  Reads numba's cache
    index path (not a public attribute); if that is not there, says False (the caller
    then treats the kernel as one to compile, which is never wrong, only slower)."""
    try:
        return Path(kernel._cache._cache_file._index_path).is_file()
    except (AttributeError, TypeError, OSError):
        return False
