"""Pure numba kernels over flat float64/int64 arrays (no pydantic, h5py, xarray, typer)."""
