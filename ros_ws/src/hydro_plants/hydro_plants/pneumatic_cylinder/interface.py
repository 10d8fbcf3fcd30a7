"""The pneumatic cylinder's topic interface: slide position in m, chamber pressures absolute,
the valve command u in V (+-2.5 V as the paper's u, amplified to 0-10 V on the rig), 500 Hz as
on the rig (seed 001, Ning & Bone 2007, Sect. II)."""
from hydro_msgs_py.interfaces import MachineInterface

INTERFACE = MachineInterface(
    machine='pneumatic_cylinder', namespace='/pneumatic',
    joints=('slide',), joint_units=('m',),
    pressures=('chamber_a', 'chamber_b'),
    commands=('valve',), command_units=('V (-2.5..2.5)',),
    control_pressures=('chamber_a', 'chamber_b'),
    control_rate=500.0,
    pressure_reference='absolute',
)
