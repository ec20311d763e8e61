"""Readers for measurement files: time series (CSV, .npz, .mat) and measured FRFs (CSV)."""

from .readers import FrfTable, TimeSeries, read_frf_csv, read_measurement, read_timeseries

__all__ = ["FrfTable", "TimeSeries", "read_frf_csv", "read_measurement", "read_timeseries"]
