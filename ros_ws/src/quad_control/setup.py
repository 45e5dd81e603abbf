"""Install script of the quad_control package (ament_python)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'quad_control'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Quadrotor tracking maintainers',
    maintainer_email='maintainers@quadrotor-tracking.org',
    description=(
        'Chapter 2 LQR tracking and Chapter 3 robust adaptive controllers and '
        'the controller node.'),
    license='Apache-2.0',
    entry_points={'console_scripts': [
        'controller_node = quad_control.controller_node:main',
    ]},
)
