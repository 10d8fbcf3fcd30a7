"""``test_twin``: a machine with two joints and two command channels that only the tests use,
to prove multi-channel commands (several controllers on one machine, commands by channel
name, one torque topic per torque frame).

This is a **test fixture, not a model from the literature**: two independent copies of the
test cylinder (:mod:`hydro_test_machine`, its equations and numbers), side by side -- joints
``left`` and ``right`` (rod positions, m), pressures ``left_chamber`` and ``right_chamber``
(Pa gauge), command channels ``left_valve`` (drives ``left``) and ``right_valve`` (drives
``right``), torque frames ``left`` and ``right`` (the actuator force p A of each rod, N, on
``/test_twin/joint_torque/left`` and ``/test_twin/joint_torque/right``). The model and its
kernel are the test cylinder's, imported from :mod:`hydro_test_machine` (both packages live
in ``tests/plugins``). It is registered by the checked-in distribution metadata
``tests/plugins/hydro_test_twin-0.1.dist-info/entry_points.txt`` (a machine and its
controller family ``p``; no identification model, no effects) and found only when
``tests/plugins`` is on ``sys.path`` (or ``PYTHONPATH``).

Modules: :mod:`.plugin` (the entry-point object, light), :mod:`.interface`, :mod:`.params`
(one cylinder parameter set per side), :mod:`.adapter` (the plant node's adapter),
:mod:`.controllers` (family ``p``: the cylinder's law per channel, on the joint the channel
drives; which channels a controller commands is the controller node's ``channels``).
"""
