"""The twin as a plug-in: the object the ``hydro.machines`` entry point ``test_twin`` names
(``tests/plugins/hydro_test_twin-0.1.dist-info/entry_points.txt``).

A test fixture, not a model from the literature (see the package docstring). Light: only the
interface and the registry's descriptor are imported here.
"""
from hydro_msgs_py.plugins import MachinePlugin

from hydro_test_twin.interface import INTERFACE

MACHINE = MachinePlugin(
    interface=INTERFACE,
    adapter='hydro_test_twin.adapter:TestTwinAdapter',
    load_params='hydro_test_twin.params:load_params',
    params_file='hydro_test_twin:params/test_twin.yaml',
    default_family='p',
    # both rods from 0.05 m: the left one up 0.12 m in 1.5 s from t = 0.25 s, the right one
    # up 0.08 m in 1.2 s from t = 0.75 s and down again after a 0.3 s dwell (the trajectory
    # spec's multi-joint form: one spec per joint, in joint order)
    trajectory={'type': 'joints', 'joints': [
        {'type': 'cycloidal', 'start': 0.05, 't0': 0.25, 'segments': [[0.12, 1.5, 0.5]]},
        {'type': 'cycloidal', 'start': 0.05, 't0': 0.75,
         'segments': [[0.08, 1.2, 0.3], [-0.08, 1.2, 0.5]]}]},
    description='test fixture: two independent test cylinders side by side, one valve each '
                '(not a model from the literature)',
    scenario={'duration': 3.0},
)

__all__ = ['MACHINE']
