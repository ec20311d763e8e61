"""Readers of measurements (time series: CSV, .npz, .mat; measured FRFs: CSV, .npz, .mat and
universal files) and of TOML configuration files. Units are applied here, once."""

from .columns import find_column, split_unit
from .csvfile import read_columns, read_header
from .frf_formats import FrfMatrix
from .multi import MultiSeries, parse_channel
from .readers import (
    FrfTable,
    TimeSeries,
    csv_text,
    read_frf_arrays,
    read_frf_csv,
    read_measurement,
    read_series,
    read_timeseries,
    read_toml,
    read_uff,
)

__all__ = ["FrfTable", "FrfMatrix", "MultiSeries", "TimeSeries", "parse_channel",
           "read_series",
           "csv_text", "find_column", "read_columns", "read_frf_csv", "read_frf_arrays",
           "read_uff", "read_header", "read_measurement", "read_timeseries", "read_toml",
           "split_unit"]
