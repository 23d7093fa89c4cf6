"""A process's own peak memory, for the benchmark's probes (numbers, never asserted).

Only the standard library is imported here: the benchmark runs this module's source in
a process that must hold nothing but the libraries it measures
(:func:`navexp.bench.benchmark.library_floor_mb`).
"""

import resource
import sys


def peak_rss_mb() -> float:
    """This process's own peak resident memory, MB.

    On Linux, the high-water mark of the memory the process runs in (``VmHWM``). Not
    ``ru_maxrss``: Linux carries that over from the process that started this one, so a
    probe started by a 300 MB benchmark reports at least 300 MB whatever it uses. Where
    there is no ``/proc`` (macOS), ``ru_maxrss`` (bytes there).
    """
    try:
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024  # kB
    except OSError:
        pass
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 2**20 if sys.platform == "darwin" else peak / 1024
