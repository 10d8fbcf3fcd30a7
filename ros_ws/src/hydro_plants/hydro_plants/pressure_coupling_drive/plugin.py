"""The hydraulic pressure-coupling drive as a plug-in (entry point ``pressure_coupling_drive``
of ``hydro.machines``, declared in hydro_plants' setup.py): its interface and where its parts
are. Light: nothing heavy is imported here."""
from hydro_msgs_py.plugins import MachinePlugin

from hydro_plants.pressure_coupling_drive.interface import INTERFACE

MACHINE = MachinePlugin(
    interface=INTERFACE,
    adapter='hydro_plants.pressure_coupling_drive.adapter:DriveAdapter',
    load_params='hydro_plants.pressure_coupling_drive.adapter:load_params',
    params_file='hydro_plants.pressure_coupling_drive:pressure_coupling_drive.yaml',
    default_family='afsmc',
    effects='hydro_plants.pressure_coupling_drive.effects:EFFECTS',
    # seed 003's multiple step (Fig. 5b): 0 -> 300 -> 600 -> 900 -> 600 -> 300 rpm, 10 s each,
    # each step a 1 s ramp with rounded corners (a speed-reference type of the drive's own,
    # hydro_controllers.pressure_coupling_drive.references)
    trajectory={'type': 'speed_steps', 'levels': [0, 300, 600, 900, 600, 300], 'hold': 10.0,
                'rise': 1.0},
    documentation='docs/models/pressure_coupling_drive.md',
    description='hydraulic pressure-coupling drive: secondary unit on an accumulator line, '
                'flywheel (Ahn, Ho & Do 2011)',
    scenario={'duration': 60.0},
)
