"""Batch flights of `trustfly experiment`: the task a worker runs (task.py), the content-hashed
cache of results (cache.py) and the local pool or Dask cluster that flies them (runner.py)."""
