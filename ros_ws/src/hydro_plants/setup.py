"""ament_python package hydro_plants: Fluid-power machine models, the effects library and
the plant node."""
from glob import glob

from setuptools import find_packages, setup

package_name = 'hydro_plants'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['*/*.yaml']},   # each machine's packaged parameter file
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/params', glob(package_name + '/*/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='hydro developers',
    maintainer_email='hydro@example.org',
    description='Fluid-power machine models, the effects library and the plant node.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'plant_node = hydro_plants.plant_node:main',
        ],
        # the machines of this package, as plug-ins (hydro_msgs_py.plugins)
        'hydro.machines': [
            'forestry_crane = hydro_plants.forestry_crane.plugin:MACHINE',
            'pneumatic_cylinder = hydro_plants.pneumatic_cylinder.plugin:MACHINE',
            'pressure_coupling_drive = hydro_plants.pressure_coupling_drive.plugin:MACHINE',
        ],
    },
)
