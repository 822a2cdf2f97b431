"""Studies at run time: run ids, the run store, executors (local pool, Dask) and the SLURM emitter.

The study *file* model lives in :mod:`sleeperstudy.config.study`; this package turns its
resolved runs into the bed -> placement -> load graph (:mod:`.graph`), keeps one folder per
run (:mod:`.store`) and executes what is missing (:mod:`.executors`, :mod:`.slurm`).
"""
