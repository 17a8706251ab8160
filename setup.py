import runpy
from pathlib import Path
from glob import glob

from setuptools import find_packages, setup

package_name = 'drill_twin'
# one executable per device of the wiring table (plain data: read without importing the package)
DEVICES = runpy.run_path(str(Path(__file__).resolve().parent / 'drill_twin' / 'core' / 'wiring.py'))['TWIN'].names

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
        ('share/' + package_name + '/scenarios', glob('scenarios/*.yaml')),
        ('share/' + package_name + '/studies', glob('studies/*.yaml')),
        ('share/' + package_name + '/strings', glob('strings/*.yaml')),
    ],
    package_data={package_name: ['host/fastdds_profile.xml']},
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='drill_twin developers',
    maintainer_email='drill-twin@example.com',
    description='Digital twin of a rotary drilling rig (stick-slip) on ROS 2 Jazzy',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            *(f'{name} = drill_twin.nodes.entry:device_main' for name in DEVICES),
            'recorder = drill_twin.nodes.entry:recorder_main',
            'replay = drill_twin.nodes.entry:replay_main',
            'twin = drill_twin.nodes.twin:main',
            'drill-twin = drill_twin.cli.entry:main',
        ],
        # this package's own plugin devices (core/plugins.py): chosen by name as another package's would be
        'drill_twin.devices': ['string_lqg = drill_twin.core.string_lqg_device:STRING_LQG'],
    },
)
