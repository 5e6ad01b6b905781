"""A frame's memory figures: the process's resident memory always, the peak of its Python
allocations (numpy arrays included) only when ``VSGL_TRACE_MEMORY=1`` is set.

Tracing is off by default because tracemalloc records every Python object an allocation makes,
and reading a mesh's loop triangles (the one collection ``foreach_get`` cannot copy as a raw
array) makes one int per index: a million-triangle mesh took 5.9 s to read traced against 0.1 s
untraced. bench/scene_scale.py times untraced frames and measures memory in traced ones.
"""
from __future__ import annotations

import os
import resource
import tracemalloc


def tracing_requested():
    return os.environ.get("VSGL_TRACE_MEMORY", "") not in ("", "0")


def resident_mib():
    """The process's resident set now (Linux /proc), else its peak so far (getrusage), MiB."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2 ** 20
    except (OSError, ValueError, IndexError):
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        return peak / 2 ** 20 if os.uname().sysname == "Darwin" else peak / 1024


class FrameMemory:
    """``with FrameMemory() as mem:`` around a frame; then ``mem.figures()`` → (resident MiB now,
    the largest resident figure sampled — at the start, after the export and at the end — and the
    peak of Python allocations in MiB, or None untraced)."""

    def __enter__(self):
        self.traced = tracing_requested() and not tracemalloc.is_tracing()
        if self.traced:
            tracemalloc.start()
        self.rss_start = resident_mib()
        self.rss_peak = self.rss_start
        return self

    def sample(self):
        self.rss_peak = max(self.rss_peak, resident_mib())

    def figures(self):
        self.sample()
        python_peak = tracemalloc.get_traced_memory()[1] / 2 ** 20 if self.traced else None
        return resident_mib(), self.rss_peak, python_peak

    def __exit__(self, *exc):
        if self.traced:
            tracemalloc.stop()
        return False
