from glob import glob

from setuptools import find_packages, setup

package_name = 'diff_drive_tracking'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config',
         glob('config/*.yaml') + glob('config/*.rviz') + glob('config/*.json')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.xml')),
        ('share/' + package_name + '/config/scenarios', glob('config/scenarios/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='diff_drive_tracking maintainers',
    maintainer_email='maintainers@diff-drive-tracking.invalid',
    description='Feedforward-feedback trajectory tracking for differential-drive robots.',
    license='Apache-2.0',
    tests_require=['pytest'],
    # sweeps on a Dask cluster (ddt montecarlo/tune/benchmark --workers, --scheduler)
    extras_require={'dask': ['dask[distributed]==2026.8.0']},
    entry_points={
        'console_scripts': [
            'ddt = diff_drive_tracking.cli:main',
            'controller = diff_drive_tracking.nodes.controller:main',
            'lifecycle_controller = diff_drive_tracking.nodes.lifecycle_controller:lifecycle_main',
            'recorder = diff_drive_tracking.nodes.recorder:main',
            'simulator = diff_drive_tracking.nodes.simulator:main',
            'trajectory_publisher = diff_drive_tracking.nodes.trajectory_publisher:main',
        ],
    },
)
