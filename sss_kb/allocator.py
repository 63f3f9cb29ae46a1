"""The memory allocator ``sss serve`` runs on: jemalloc when the machine has it, else the C library's.

Oxigraph allocates and frees many small blocks as it evaluates a query (each row of a sort, a join or a
group), and in this process they go to the C library's malloc, since pyoxigraph uses Rust's system
allocator. glibc's malloc is markedly slower at that than jemalloc, which Debian ships as
``libjemalloc2``: ``bench/server_load.py`` runs the heavy command-post queries both ways. The allocator
of a process is chosen when it starts, so ``sss serve`` starts itself again with jemalloc preloaded
when it finds the library, once; ``SSS_ALLOCATOR=system`` keeps the C library's.
"""

from __future__ import annotations

import ctypes.util
import functools
import os
import sys

_MARK = "_SSS_ALLOCATOR_CHOSEN"   # set for the restarted process, so that it never restarts again


@functools.cache   # chosen when the process started
def allocator() -> str:
    """``"jemalloc"`` when this process allocates with jemalloc, else ``"system"``."""
    try:
        with open("/proc/self/maps") as maps:
            return "jemalloc" if any("jemalloc" in line for line in maps) else "system"
    except OSError:   # not Linux
        return "system"


def restart_with_jemalloc() -> None:
    """Replace this process by the same command with jemalloc preloaded, when the machine has jemalloc and
    ``SSS_ALLOCATOR`` is not ``system``; return when there is nothing to do."""
    if os.environ.get("SSS_ALLOCATOR", "jemalloc") == "system" or os.environ.get(_MARK) or not sys.platform.startswith(
            "linux") or allocator() == "jemalloc":
        return
    library = ctypes.util.find_library("jemalloc")
    if library is None:
        return
    preload = " ".join(filter(None, (os.environ.get("LD_PRELOAD"), library)))
    sys.stdout.flush()
    sys.stderr.flush()
    os.execve(sys.executable, sys.orig_argv, {**os.environ, "LD_PRELOAD": preload, _MARK: "1"})
