"""Install script of the quad_topology package (ament_python)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'quad_topology'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', glob('config/*.yaml') + glob('config/*.rviz')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Quadrotor tracking maintainers',
    maintainer_email='maintainers@quadrotor-tracking.org',
    description=(
        'Virtual leader and switching-topology manager of Chapter 4 (in progress).'),
    license='Apache-2.0',
    entry_points={'console_scripts': [
        'leader_node = quad_topology.leader_node:main',
        'topology_node = quad_topology.topology_node:main',
        'markers_node = quad_topology.markers_node:main',
    ]},
)
