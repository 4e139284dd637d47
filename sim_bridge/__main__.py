import os

# One BLAS thread per host: idle OpenBLAS workers spin, and every host is its
# own process with its own rate loops, so extra BLAS threads only steal cores.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

from sim_bridge.host import main  # noqa: E402

raise SystemExit(main())
