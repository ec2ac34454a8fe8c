"""Files and people: TOML problem files, studies on Dask, reports, tables and figures."""
