"""The forestry crane's identification: its model for the generic tools and the paper's
calibration procedure (seed 000 Sect. 4.1)."""
