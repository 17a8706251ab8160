"""Studies: grids of monolithic runs (the same devices as the nodes), on local cores or a Dask cluster."""
