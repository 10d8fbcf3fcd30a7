"""ament_python package hydro_controllers: Controller families, trajectories, the controller
node and the reference node."""
from glob import glob

from setuptools import find_packages, setup

package_name = 'hydro_controllers'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['*/params/*.yaml']},   # each machine's controller files
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        *[('share/' + package_name + '/' + d[len(package_name) + 1:], glob(d + '/*.yaml'))
          for d in sorted(glob(package_name + '/*/params'))],
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='hydro developers',
    maintainer_email='hydro@example.org',
    description='Controller families, trajectories, the controller node and the reference node.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'controller_node = hydro_controllers.controller_node:main',
            'reference_node = hydro_controllers.reference_node:main',
        ],
        # speed-reference types of the pressure-coupling drive (trajectory types as plug-ins,
        # hydro_controllers.trajectories.plugin_trajectory_types)
        'hydro.trajectory_types': [
            'speed_profile = hydro_controllers.pressure_coupling_drive.references:speed_profile',
            'speed_steps = hydro_controllers.pressure_coupling_drive.references:speed_steps',
            'speed_sine = hydro_controllers.pressure_coupling_drive.references:speed_sine',
            'speed_triangle = hydro_controllers.pressure_coupling_drive.references:speed_triangle',
            'ten_mode = hydro_controllers.pressure_coupling_drive.references:ten_mode',
        ],
        # the controller families of this package's machines, as plug-ins
        # (<machine>.<family>; hydro_msgs_py.plugins)
        'hydro.controller_families': [
            'forestry_crane.pid = hydro_controllers.forestry_crane.families:PID',
            'forestry_crane.smc1 = hydro_controllers.forestry_crane.families:SMC1',
            'forestry_crane.smc1_sd = hydro_controllers.forestry_crane.families:SMC1_SD',
            'forestry_crane.smc2 = hydro_controllers.forestry_crane.families:SMC2',
            'forestry_crane.smc2_sd = hydro_controllers.forestry_crane.families:SMC2_SD',
            'pneumatic_cylinder.smcl = hydro_controllers.pneumatic_cylinder.families:SMCL',
            'pneumatic_cylinder.smcn = hydro_controllers.pneumatic_cylinder.families:SMCN',
            'pressure_coupling_drive.pid = hydro_controllers.pressure_coupling_drive.families:PID',
            'pressure_coupling_drive.smc = hydro_controllers.pressure_coupling_drive.families:SMC',
            'pressure_coupling_drive.afsmc = '
            'hydro_controllers.pressure_coupling_drive.families:AFSMC',
            'pressure_coupling_drive.bench = '
            'hydro_controllers.pressure_coupling_drive.families:BENCH',
            'pressure_coupling_drive.identification = '
            'hydro_controllers.pressure_coupling_drive.families:IDENTIFICATION',
        ],
    },
)
