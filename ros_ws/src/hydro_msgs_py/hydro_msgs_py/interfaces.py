"""A machine's topic interface: topic names, joint/actuator/pressure names and units (REP-103, SI).

A machine's interface is fixed data, declared by its plug-in (``hydro_plants/<machine>/``,
found through :mod:`hydro_msgs_py.plugins`): the plant node publishes exactly these topics,
the controller and reference nodes subscribe to them, the recorder records them, and the
README's topic table is checked against them.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace


@dataclass(frozen=True)
class MachineInterface:
    """What one machine exposes on the graph.

    ``joints`` are the actuated joints in ``joint_states`` (position rad or m, velocity rad/s or
    m/s, effort = actuator force N, as the actuator applies it); ``pressures`` are the
    ``FluidPressure`` topics (Pa, gauge for hydraulics, absolute for pneumatics);
    ``commands`` are the actuator command channels (normalised valve spool in [-1, 1] unless
    stated). ``torque_frames`` are the joints whose torque is published (``WrenchStamped``,
    ``wrench.torque.z``): on ``<ns>/joint_torque`` for one frame, on one topic per frame
    ``<ns>/joint_torque/<frame>`` for several (:attr:`torque_topics`).
    """

    machine: str                      # the machine's id (its plug-in's name)
    namespace: str                    # absolute, e.g. '/<machine>'
    joints: tuple[str, ...]
    joint_units: tuple[str, ...]      # 'rad' or 'm' per joint
    pressures: tuple[str, ...]        # names of the pressure topics
    commands: tuple[str, ...]         # names of command channels
    command_units: tuple[str, ...]
    torque_frames: tuple[str, ...] = field(default=())  # joints whose torque is published
    control_pressures: tuple[str, ...] = field(default=())  # what controllers subscribe to
    control_rate: float = 1000.0      # Hz, the nodes' default control rate for this machine
    pressure_reference: str = 'gauge'  # 'gauge' or 'absolute': what the pressure topics hold

    # --- topic names -------------------------------------------------------------------
    @property
    def joint_states(self) -> str:
        return f'{self.namespace}/joint_states'

    def pressure(self, name: str) -> str:
        if name not in self.pressures:
            raise KeyError(f'{self.machine} has no pressure {name!r}; has {self.pressures}')
        return f'{self.namespace}/pressure/{name}'

    @property
    def pressure_topics(self) -> tuple[str, ...]:
        return tuple(self.pressure(n) for n in self.pressures)

    @property
    def joint_torque(self) -> str:
        """The torque topic of a machine with one torque frame (``torque_frames[0]``);
        with several, each frame has its own topic (:attr:`torque_topics`)."""
        return f'{self.namespace}/joint_torque'

    def torque_topic(self, frame: str) -> str:
        """The ``WrenchStamped`` topic of torque frame ``frame``: ``<ns>/joint_torque`` when
        the machine has one torque frame, ``<ns>/joint_torque/<frame>`` when it has several."""
        if frame not in self.torque_frames:
            raise KeyError(f'{self.machine} has no torque frame {frame!r}; has '
                           f'{self.torque_frames}')
        if len(self.torque_frames) == 1:
            return self.joint_torque
        return f'{self.joint_torque}/{frame}'

    @property
    def torque_topics(self) -> tuple[str, ...]:
        """The torque topics, one per torque frame in ``torque_frames`` order (none without
        torque frames)."""
        return tuple(self.torque_topic(f) for f in self.torque_frames)

    @property
    def command(self) -> str:
        return f'{self.namespace}/command'

    @property
    def reference(self) -> str:
        return f'{self.namespace}/reference'

    @property
    def plant_status(self) -> str:
        return f'{self.namespace}/plant/status'

    @property
    def active_controller(self) -> str:
        return f'{self.namespace}/controller/active'

    @property
    def clock(self) -> str:
        return '/clock'

    def in_namespace(self, namespace: str) -> 'MachineInterface':
        """This interface with its topics under ``namespace`` instead of the machine's own
        (``/crane2``: a second crane of the same kind in one ROS domain). ``''`` or ``'/'``
        keeps the machine's namespace. The clock stays ``/clock``: a machine of its own time
        line gets one by remapping, ``-r /clock:=/crane2/clock`` on its nodes (ROS's rule for
        several simulations in one domain)."""
        ns = '/' + namespace.strip('/')
        if ns == '/' or ns == self.namespace:
            return self
        return replace(self, namespace=ns)

    def all_topics(self) -> list[str]:
        """Every topic of this machine plus ``/clock`` (what a recorder records)."""
        topics = [self.clock, self.joint_states, *self.pressure_topics, self.command,
                  self.reference, self.plant_status, self.active_controller]
        topics[2:2] = self.torque_topics
        return topics


def machine_interface(machine: str) -> MachineInterface:
    """The interface of the installed machine ``machine`` (:mod:`hydro_msgs_py.plugins`); a
    clear error listing the installed machines otherwise."""
    from hydro_msgs_py.plugins import interface
    return interface(machine)


def node_interface(machine: str, node_namespace: str) -> MachineInterface:
    """The interface a node of ``machine`` running in ``node_namespace`` uses: the machine's
    topics under the node's namespace when it runs in one (``-r __ns:=/crane2``), under the
    machine's own namespace when it runs in the root namespace."""
    return machine_interface(machine).in_namespace(node_namespace)


def installed_interfaces() -> dict[str, MachineInterface]:
    """machine -> interface of every installed machine plug-in."""
    from hydro_msgs_py.plugins import machines
    return {name: plugin.interface for name, plugin in machines().items()}


def default_control_rate(machine: str) -> float:
    """The nodes' default control rate of ``machine`` (Hz): 1000 for an unknown or empty id,
    so the adapter, not this lookup, reports the unknown machine."""
    from hydro_msgs_py.plugins import PluginError, interface
    try:
        return interface(machine).control_rate
    except PluginError:
        return 1000.0


TYPES = {
    'joint_states': 'sensor_msgs/msg/JointState',
    'pressure': 'sensor_msgs/msg/FluidPressure',
    'joint_torque': 'geometry_msgs/msg/WrenchStamped',
    'command': 'sensor_msgs/msg/JointState',
    'reference': 'trajectory_msgs/msg/JointTrajectory',
    'plant_status': 'diagnostic_msgs/msg/DiagnosticArray',
    'active_controller': 'diagnostic_msgs/msg/DiagnosticArray',
    'clock': 'rosgraph_msgs/msg/Clock',
}


def topic_type(mi: MachineInterface, topic: str) -> str:
    """The ROS type name of one of ``mi``'s topics."""
    if topic == mi.clock:
        return TYPES['clock']
    if topic == mi.joint_states:
        return TYPES['joint_states']
    if topic in mi.pressure_topics:
        return TYPES['pressure']
    if topic in mi.torque_topics:
        return TYPES['joint_torque']
    for key in ('command', 'reference', 'plant_status', 'active_controller'):
        if topic == getattr(mi, key):
            return TYPES[key]
    raise KeyError(f'{topic} is not a topic of {mi.machine}')
