"""Flexure-mechanism matrix model (planar, 3 DOF per node) and dimension optimisation."""
