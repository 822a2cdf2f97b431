"""Files: the HDF5 schema (one module names everything), checkpoints, time series, NetCDF."""
