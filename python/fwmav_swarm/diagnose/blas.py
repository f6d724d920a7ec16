"""NumPy's BLAS held to one thread while a diagnosis runs.

The diagnosis does many small matrix products (per-block normal equations, projections, bootstrap
sums over a few thousand samples). OpenBLAS splits each over its threads, and its threads spin
while they wait: when anything else keeps the cores busy (the engine's OpenMP threads, a second
process, a sweep) they thrash. Measured on the 2-core machine with one other busy process: 20 calls
of nuisance._block_sums on a thermal record (4 channels x 6000 samples, 80 blocks) took 70.4 s with
OpenBLAS's default threads and 0.69 s with one (100x); a thermal diagnosis's first delay estimate
went from seconds to minutes. One thread is also the faster choice on an idle machine for
products this small.
"""
from __future__ import annotations

from functools import wraps

from threadpoolctl import threadpool_limits


def one_blas_thread(f):
    """Run f with the BLAS of every loaded library limited to one thread (restored afterwards)."""
    @wraps(f)
    def wrapper(*args, **kwargs):
        with threadpool_limits(limits=1, user_api="blas"):
            return f(*args, **kwargs)
    return wrapper
