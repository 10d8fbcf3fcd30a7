# test_twin: two independent test cylinders side by side (a test fixture of the multi-channel
# commands, not a machine from the literature). Each side is a test_cylinder parameter set:
# the packaged tests/plugins/hydro_test_machine/params/test_cylinder.yaml with the side's
# entries over it (any of its fields, SI units, pressures gauge).
machine: test_twin
left: {}
right: {}
