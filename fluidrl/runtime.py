"""The process's thread policy, set in one place: OpenMP's wait policy, numba's threads and torch's.

numba (OpenMP layer) and torch each run their own thread pool. The wait policy is read by each
OpenMP runtime when it loads, so it is set here, on the first import of ``fluidrl`` (before the
solver or torch loads a runtime); the thread counts may change at any time through
:func:`set_threads`.

Measured on 2 cores (``fluidrl bench train`` prints the same split): with ``OMP_WAIT_POLICY=ACTIVE``
a batched balance step (16 x 80 x 48) and a policy forward pass alternate at 7.1 ms per step with
one torch thread and 6.6 ms with two; with PASSIVE, 8.3 ms and 9.1 ms: the sleeping pools cost more
in wake-ups than the spinning ones cost in contention, because the solver and the network never
run at the same time.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

WAIT_POLICIES = ("ACTIVE", "PASSIVE")

# Spin-waiting worker threads cut the ~100 us cost of starting a parallel region; a user's own
# OMP_WAIT_POLICY wins.
os.environ.setdefault("OMP_WAIT_POLICY", "ACTIVE")


@dataclass(frozen=True)
class ThreadPolicy:
    """Threads for the solver and the networks of one process (0: all cores)."""

    numba_threads: int = 0
    torch_threads: int = 0


def cores() -> int:
    """CPU cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def set_threads(policy: ThreadPolicy) -> ThreadPolicy:
    """Apply a policy to numba and (if it is imported or importable) torch; returns the counts used."""
    import numba

    n_numba = min(policy.numba_threads or cores(), numba.config.NUMBA_NUM_THREADS)
    numba.set_num_threads(n_numba)
    n_torch = policy.torch_threads or cores()
    try:
        import torch
    except ImportError:
        return ThreadPolicy(n_numba, 0)
    torch.set_num_threads(n_torch)
    return ThreadPolicy(n_numba, n_torch)
