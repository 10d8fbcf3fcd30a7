"""The forestry crane boom as a plug-in (entry point ``forestry_crane`` of ``hydro.machines``,
declared in hydro_plants' setup.py): its interface and where its parts are. Light: nothing
heavy is imported here."""
from hydro_msgs_py.plugins import MachinePlugin

from hydro_plants.forestry_crane.interface import INTERFACE

MACHINE = MachinePlugin(
    interface=INTERFACE,
    adapter='hydro_plants.forestry_crane.adapter:CraneAdapter',
    load_params='hydro_plants.forestry_crane.params:load_crane_params',
    params_file='hydro_plants.forestry_crane:forestry_crane.yaml',
    default_family='smc1_sd',
    effects='hydro_plants.forestry_crane.effects:EFFECTS',
    # 1 s at rest at 0 rad, lift 0.4 rad in 1.6 s (peak 0.5 rad/s, about 70 % of the
    # full-open raising speed), dwell 1.4 s, lower 0.4 rad in 5 s (peak 0.16 rad/s: the valve
    # lowers about 3x slower than it raises, 0.22 rad/s full open), rest 1 s: 10 s.
    trajectory={'type': 'cycloidal', 'start': 0.0, 't0': 1.0,
                'segments': [[0.4, 1.6, 1.4], [-0.4, 5.0, 1.0]]},
    documentation='docs/models/forestry_crane.md',
    description='forestry crane inner boom, hydraulic cylinder with a regenerative chamber '
                '(La Hera & Ortiz Morales 2015)',
    scenario={'duration': 10.0, 'preset': 'nominal',
              'preset_help': "plant configuration preset: 'nominal' or 'perturbed' (telescope "
                             "70 %, outer boom moved, 130 kg logs; the paper's perturbed test)"},
)
