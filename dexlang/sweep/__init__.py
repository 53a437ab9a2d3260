"""Sweeps: one program planned at many points of a parameter space, on Dask (``dex sweep``).

* :mod:`~dexlang.sweep.space` - ``--param``/``--set`` values, grids and Sobol' samples;
* :mod:`~dexlang.sweep.overrides` - the names a sweep may set, and setting them;
* :mod:`~dexlang.sweep.bundle` - program bundles sent to workers, and the workers' cache;
* :mod:`~dexlang.sweep.point` - one point planned, and its row;
* :mod:`~dexlang.sweep.engine` - Dask distributed: an embedded LocalCluster or a scheduler;
* :mod:`~dexlang.sweep.results` - the JSON Lines journal, Parquet, resuming;
* :mod:`~dexlang.sweep.summary` and :mod:`~dexlang.sweep.plots` - what a person reads;
* :mod:`~dexlang.sweep.cli` - the command (its registrar imports nothing heavy).

Nothing is imported here, so that registering ``dex sweep`` costs nothing.
"""

__all__: list[str] = []
