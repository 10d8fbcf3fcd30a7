"""The test cylinder's topic interface (a test fixture, not a machine from the literature):
rod position in m, one chamber pressure (gauge), one valve command in [-1, 1], 200 Hz."""
from hydro_msgs_py.interfaces import MachineInterface

INTERFACE = MachineInterface(
    machine='test_cylinder', namespace='/test_cylinder',
    joints=('rod',), joint_units=('m',),
    pressures=('chamber',),
    commands=('valve',), command_units=('1 (-1..1)',),
    control_pressures=('chamber',),
    control_rate=200.0,
    pressure_reference='gauge',
)
