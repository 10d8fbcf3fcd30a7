"""The pneumatic cylinder's scenarios: the experiment of seed 001 (Ning & Bone 2007, Tables
I-VI; :mod:`hydro_scenarios.pneumatic_cylinder.experiment`)."""
