"""The pressure-coupling drive's topic interface (seed 003, Ahn, Ho & Do 2011, Sect. 4).

* joint ``flywheel`` (rad): position = the shaft angle (the bench has no encoder: the angle is
  the integral of the shaft speed, published for ``ros2 topic echo`` and Foxglove), velocity =
  the speed sensor SS (rad/s), effort = the shaft torque Ta of the torque sensor (N m);
* the shaft torque also on ``/drive/joint_torque`` (``WrenchStamped``, ``torque.z``);
* pressures ``hp`` (the HP line = accumulator gas pressure ps) and ``lp`` (the LP line pr),
  gauge, Pa;
* three command channels, as the bench's PC drives them (the paper's u2, u1 and u3): the DCM
  voltage of PM2's displacement control (V, +-10), the pump P1 command (-1 = the pump's own
  pressure switch, 0 = off, 1 = on) and the brake torque of the reducing-valve brake (N m,
  0..200, opposing the rotation). The speed controllers command ``dcm_voltage``; the bench
  program of the same families (or a node of its own) commands ``pump`` and ``brake_torque``;
* 500 Hz, the paper's Ts = 2 ms.
"""
from hydro_msgs_py.interfaces import MachineInterface

INTERFACE = MachineInterface(
    machine='pressure_coupling_drive', namespace='/drive',
    joints=('flywheel',), joint_units=('rad',),
    pressures=('hp', 'lp'),
    commands=('dcm_voltage', 'pump', 'brake_torque'),
    command_units=('V (-10..10)', '1 (-1 pressure switch, 0 off, 1 on)', 'N m (0..200)'),
    torque_frames=('flywheel',),
    control_pressures=('hp', 'lp'),
    control_rate=500.0,
    pressure_reference='gauge',
)
