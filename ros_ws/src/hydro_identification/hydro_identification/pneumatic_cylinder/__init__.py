"""The pneumatic cylinder's identification model (calibrated by the generic output-error
estimator)."""
