"""Closed-loop verification: margins, bandwidth, stability."""
