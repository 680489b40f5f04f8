"""Batch feature extraction on Dask (issue 22): to come."""
