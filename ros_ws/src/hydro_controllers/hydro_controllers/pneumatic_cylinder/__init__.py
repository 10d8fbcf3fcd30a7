"""The pneumatic cylinder's controller families (seed 001): SMCL and SMCN, their parameter
files (``params/<family>.yaml``) and the identification experiment's valve inputs
(``params/excitation.yaml``); registered in ``hydro.controller_families``
(:mod:`hydro_controllers.pneumatic_cylinder.families`)."""
