"""Identification: ``hydro-identify`` (fit, validate, diagnose) on recordings read through
topic maps (``signals``), conditioning, the generic output-error fit, the diagnosis of missing
effects; each machine's identification model is a plug-in in its folder (``models``).
Recordings are read with :mod:`hydro_recording`."""
