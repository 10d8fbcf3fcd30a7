"""The forestry crane's topic interface (names, units, rates; the README's topic table)."""
from hydro_msgs_py.interfaces import MachineInterface

INTERFACE = MachineInterface(
    machine='forestry_crane', namespace='/crane',
    joints=('boom_lift',), joint_units=('rad',),
    pressures=('chamber_a', 'chamber_b', 'supply'),
    commands=('boom_valve',), command_units=('1 (spool, -1..1)',),
    torque_frames=('boom_lift',),
    control_pressures=('chamber_a', 'chamber_b'),
)
