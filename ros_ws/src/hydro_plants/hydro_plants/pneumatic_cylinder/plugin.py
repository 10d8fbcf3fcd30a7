"""The pneumatic rodless cylinder as a plug-in (entry point ``pneumatic_cylinder`` of
``hydro.machines``, declared in hydro_plants' setup.py): its interface and where its parts
are. Light: nothing heavy is imported here."""
from hydro_msgs_py.plugins import MachinePlugin

from hydro_plants.pneumatic_cylinder.interface import INTERFACE

MACHINE = MachinePlugin(
    interface=INTERFACE,
    adapter='hydro_plants.pneumatic_cylinder.adapter:PneumaticAdapter',
    load_params='hydro_plants.pneumatic_cylinder.params:load_pneumatic_params',
    params_file='hydro_plants.pneumatic_cylinder:pneumatic_cylinder.yaml',
    default_family='smcn',
    effects='hydro_plants.pneumatic_cylinder.effects:EFFECTS',
    # seed 001's multiple cycloidal trajectory (eqs. (23)-(26);
    # docs/models/pneumatic_cylinder.md): moves of 100, 150, -250 and 3 mm from A = 0.63, 0.94,
    # -1.58 [R], 0.21 m/s^2 and omega = 6.3, 6.3, 6.3 [R], 20.9 rad/s, each followed by a 2 s
    # dwell, from -0.1 m after 1 s at rest [A]: 13.3 s.
    trajectory={'type': 'cycloidal', 'start': -0.1, 't0': 1.0, 'segments': [
        {'acceleration': 0.63, 'omega': 6.3, 'dwell_after': 2.0},
        {'acceleration': 0.94, 'omega': 6.3, 'dwell_after': 2.0},
        {'acceleration': -1.58, 'omega': 6.3, 'dwell_after': 2.0},
        {'acceleration': 0.21, 'omega': 20.9, 'dwell_after': 2.0}]},
    excitation='hydro_controllers.pneumatic_cylinder:params/excitation.yaml',
    documentation='docs/models/pneumatic_cylinder.md',
    description='pneumatic rodless cylinder servo, proportional valve (Ning & Bone 2007)',
    scenario={'duration': 13.3},
)
