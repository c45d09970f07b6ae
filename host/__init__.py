"""Host toolchain for an iPAM jumping rig: dataset, calibration, table, firmware, rig."""

import os

# BLAS single-threaded unless the user asks otherwise, set before numpy loads it.
# The fits' matrices are small (thousands of rows by tens of columns), where a
# threaded BLAS costs more than it gives (an SVD per iteration took 30 times as
# long with two threads on a loaded 2-core machine), and a threaded BLAS sums in
# an order that depends on the thread count: the ill-conditioned dynamic fit
# turned that into different parameters (data/reference: cd_small 0.87274 with
# one thread, 0.87276 with two). Parallel work is done by processes instead
# (host.jobs), whose results do not depend on how many there are.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

__version__ = "0.1.0"
