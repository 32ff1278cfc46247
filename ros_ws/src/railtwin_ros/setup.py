import xml.etree.ElementTree as ET
from pathlib import Path

from setuptools import find_packages, setup

PACKAGE = 'railtwin_ros'
# The version is written once, in package.xml (colcon and rosdep read it there).
VERSION = ET.parse(Path(__file__).with_name('package.xml')).findtext('version')  # noqa: S314  # our own file

setup(
    name=PACKAGE,
    version=VERSION,
    packages=find_packages(include=[PACKAGE, f'{PACKAGE}.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
        (f'share/{PACKAGE}/config', [str(p) for p in sorted(Path('config').glob('*.yaml'))]),
        (f'share/{PACKAGE}/config', ['config/fastdds_profiles.xml']),
        (f'share/{PACKAGE}/layouts', [str(p) for p in sorted(Path('layouts').glob('railtwin.*'))]),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='railtwin developers',
    maintainer_email='railtwin@example.invalid',
    description='ROS 2 adapters of the railtwin core and the bag and topic tools.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'synthetic_source = railtwin_ros.entry:synthetic_source',
            'topic_monitor = railtwin_ros.entry:topic_monitor',
            'record = railtwin_ros.entry:record',
            'replay = railtwin_ros.entry:replay',
            'run_status = railtwin_ros.entry:run_status',
            'live_view = railtwin_ros.entry:live_view',
        ],
    },
)
