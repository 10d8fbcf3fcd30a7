"""Hydraulic pressure-coupling drive (seed 003, MODELS.md section D): so far the secondary
unit and flywheel at a given line pressure."""
