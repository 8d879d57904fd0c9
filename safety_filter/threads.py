"""The BLAS thread pool of the filter's process (``FilterConfig.blas_threads``).

numpy's BLAS (OpenBLAS in the PyPI wheels) keeps a pool of one thread per core. The filter's
products are small (the QP's rows by its 16-21 variables), so more threads make none of them
faster, and on a 2-core computer the pool's threads stall the tick when they wake: with 100
person slots the slowest of 4,000 ticks took about twice as long with the pool as with one
thread (docs/benchmarking.md, "BLAS threads"). So a filter sets the process's BLAS pools to
``FilterConfig.blas_threads`` threads when it is built (through threadpoolctl, which finds every
BLAS library loaded); 0 leaves them as they are.
"""

from __future__ import annotations

import logging

logger = logging.getLogger(__name__)


def limit_blas_threads(threads: int) -> None:
    """Set every BLAS library loaded in this process to ``threads`` threads (0: leave them);
    process-wide and lasting, as an ``OPENBLAS_NUM_THREADS`` set before the import would be."""
    if threads == 0:
        return
    from threadpoolctl import ThreadpoolController

    blas = ThreadpoolController().select(user_api="blas")
    pools = blas.info()
    changed = [pool["filepath"] for pool in pools if pool["num_threads"] != threads]
    if not pools:  # a BLAS threadpoolctl does not know (3.5 knows numpy's and scipy's)
        logger.info("no BLAS library found by threadpoolctl: its threads are left as they are")
    elif changed:
        blas.limit(limits=threads)
        logger.info(
            "BLAS set to %d thread(s) in this process (FilterConfig.blas_threads): %s",
            threads,
            ", ".join(changed),
        )


__all__ = ["limit_blas_threads"]
