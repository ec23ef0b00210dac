"""Keep numba's on-disk cache of the model's kernels honest.

numba keys each cached function on its own module's file stamp only: a kernel in ``leap_batch.py``
that inlines ``stance_integrator.py``'s kernels keeps its stale compiled copy after that file
changes (seen here: lift-off times that differ from the single-leap path in the last bit). So
the cache is stamped with a hash of every kernel module's source, and a changed hash deletes
the cached objects before any kernel is imported; numba then recompiles them once.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

KERNEL_MODULES = ("leap_batch.py", "leg.py", "stance_dynamics.py", "stance_integrator.py",
                  "stance_summary.py", "touchdown.py", "touchdown_impact.py")
"""The model's modules with numba-compiled (cached) functions."""
STAMP_FILE = "kernels.sha256"


def kernel_source_hash(folder: Path, modules=KERNEL_MODULES) -> str:
    h = hashlib.sha256()
    for name in modules:
        h.update(name.encode())
        h.update((folder / name).read_bytes())
    return h.hexdigest()


def invalidate_stale_cache(folder: Path | None = None, modules=KERNEL_MODULES) -> bool:
    """Delete the cached kernels in ``folder/__pycache__`` if the kernel sources changed since
    they were cached; True when it deleted something. A read-only install is left alone
    (numba does not cache there either)."""
    folder = Path(__file__).parent if folder is None else Path(folder)
    cache = folder / "__pycache__"
    stamp = cache / STAMP_FILE
    try:
        digest = kernel_source_hash(folder, modules)
        if stamp.exists() and stamp.read_text() == digest:
            return False
        stale = [p for p in cache.glob("*.nb[ic]")] if cache.is_dir() else []
        for p in stale:
            p.unlink(missing_ok=True)
        cache.mkdir(exist_ok=True)
        stamp.write_text(digest)
        return bool(stale)
    except OSError:
        return False
