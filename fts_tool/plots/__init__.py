"""Matplotlib figures (Agg backend; imported only by commands that plot)."""
