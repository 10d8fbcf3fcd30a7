"""The twin's topic interface (a test fixture, not a machine from the literature): two rods
in m, one chamber pressure each (gauge), one valve command each in [-1, 1], both torque
frames (the actuator force along each rod, N), 200 Hz."""
from hydro_msgs_py.interfaces import MachineInterface

INTERFACE = MachineInterface(
    machine='test_twin', namespace='/test_twin',
    joints=('left', 'right'), joint_units=('m', 'm'),
    pressures=('left_chamber', 'right_chamber'),
    commands=('left_valve', 'right_valve'), command_units=('1 (-1..1)', '1 (-1..1)'),
    torque_frames=('left', 'right'),
    control_pressures=('left_chamber', 'right_chamber'),
    control_rate=200.0,
    pressure_reference='gauge',
)
