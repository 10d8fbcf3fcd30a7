"""The pneumatic cylinder's controller families as plug-ins (entry points
``pneumatic_cylinder.smcl`` and ``pneumatic_cylinder.smcn`` of ``hydro.controller_families``):
the laws, their file checker and their packaged files are in
:mod:`hydro_controllers.pneumatic_cylinder.smc` (seed 001, Ning & Bone 2007, Sect. IV)."""
from hydro_msgs_py.plugins import ControllerFamily

SMCL = ControllerFamily(
    machine='pneumatic_cylinder', family='smcl',
    make='hydro_controllers.pneumatic_cylinder.smc:make',
    load_config='hydro_controllers.pneumatic_cylinder.smc:load_config',
    params_file='hydro_controllers.pneumatic_cylinder:params/smcl.yaml',
    description='sliding mode on the linearised third-order model (seed 001 eqs. (8)-(12))')
SMCN = ControllerFamily(
    machine='pneumatic_cylinder', family='smcn',
    make='hydro_controllers.pneumatic_cylinder.smc:make',
    load_config='hydro_controllers.pneumatic_cylinder.smc:load_config',
    params_file='hydro_controllers.pneumatic_cylinder:params/smcn.yaml',
    description='sliding mode on the nonlinear model with a valve table (seed 001 eqs. '
                '(13)-(22))')
