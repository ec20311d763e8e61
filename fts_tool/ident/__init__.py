"""Frequency-response identification: FRF estimation, model structures, fitting."""
