"""ament_python package hydro_recording: Recording and inspection (the recorder node, the
rosbag2/MCAP writer and reader, hydro-inspect)."""
from setuptools import find_packages, setup

package_name = 'hydro_recording'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='hydro developers',
    maintainer_email='hydro@example.org',
    description='Recording and inspection: the recorder node, the rosbag2/MCAP writer and '
                'reader, hydro-inspect.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'recorder = hydro_recording.recorder_node:main',
            'hydro-inspect = hydro_recording.inspect_cli:main',
        ],
    },
)
