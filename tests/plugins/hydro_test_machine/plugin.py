"""The test cylinder as a plug-in: the object the ``hydro.machines`` entry point
``test_cylinder`` names (``tests/plugins/hydro_test_machine-0.1.dist-info/entry_points.txt``).

A test fixture, not a model from the literature (see the package docstring). Light: only the
interface and the registry's descriptor are imported here; the adapter, the parameter loader,
the effects and the kernel are named as ``'module:attribute'`` strings and imported on use.
"""
from hydro_msgs_py.plugins import MachinePlugin

from hydro_test_machine.interface import INTERFACE

MACHINE = MachinePlugin(
    interface=INTERFACE,
    adapter='hydro_test_machine.adapter:TestCylinderAdapter',
    load_params='hydro_test_machine.params:load_params',
    params_file='hydro_test_machine:params/test_cylinder.yaml',
    default_family='p',
    # from 0.05 m after 1 s at rest: up 0.15 m in 2 s (peak 0.15 m/s, about 65 % of the
    # full-opening speed), 1.5 s dwell, down 0.15 m in 2 s, 1.5 s dwell: 8 s
    trajectory={'type': 'cycloidal', 'start': 0.05, 't0': 1.0,
                'segments': [[0.15, 2.0, 1.5], [-0.15, 2.0, 1.5]]},
    effects='hydro_test_machine.effects:EFFECTS',
    excitation='hydro_test_machine:params/excitation.yaml',
    description='test fixture: a mass on a vertical single-acting hydraulic cylinder '
                '(not a model from the literature)',
    scenario={'duration': 8.0},
)

__all__ = ['MACHINE']
