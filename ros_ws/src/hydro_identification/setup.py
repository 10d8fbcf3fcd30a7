"""ament_python package hydro_identification: identification (hydro-identify: fit, validate,
diagnose), topic maps and signals, conditioning, output error, diagnosis."""
from glob import glob

from setuptools import find_packages, setup

package_name = 'hydro_identification'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['params/*.yaml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/params', glob(package_name + '/params/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='hydro developers',
    maintainer_email='hydro@example.org',
    description='Identification: hydro-identify (fit, validate, diagnose), topic maps, signals, '
                'conditioning, output error, diagnosis.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'hydro-identify = hydro_identification.identify_cli:main',
        ],
        # the identification models of this package's machines, as plug-ins
        # (hydro_msgs_py.plugins)
        'hydro.identification_models': [
            'forestry_crane = hydro_identification.forestry_crane.model:MODEL',
            'pneumatic_cylinder = hydro_identification.pneumatic_cylinder.model:MODEL',
            'pressure_coupling_drive = hydro_identification.pressure_coupling_drive.model:MODEL',
        ],
    },
)
