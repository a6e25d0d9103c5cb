"""Design studies: `fin sweep` (every design of a grid or a sample) and `fin optimize` (a
multi-objective search), their designs evaluated on a Dask cluster.

    spec.py       the study file: base case, varied keys, sampling, analyses, optimize
    designs.py    designs from the sampling, the metrics of a result, constraint expressions
    evaluate.py   one design on a worker: `runs.run_modal` / `runs.run_dynamic` and its metrics
    engine.py     the Dask engine (the only module that imports dask): submit, as_completed
    table.py      designs.csv / Parquet with units, resume, plots, the Pareto set
    optimize.py   optuna's ask/tell loop, its study stored in SQLite
"""
