"""Install script of the quad_recorder package (ament_python)."""

from setuptools import find_packages, setup

PACKAGE = 'quad_recorder'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Quadrotor tracking maintainers',
    maintainer_email='maintainers@quadrotor-tracking.org',
    description='Crash-safe rosbag2 (MCAP) recorder node and the bag reader of the reports.',
    license='Apache-2.0',
    entry_points={'console_scripts': [
        'recorder = quad_recorder.recorder_node:main',
    ]},
)
