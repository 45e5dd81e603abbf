"""Install script of the quad_offline package (ament_python)."""

from setuptools import find_packages, setup

PACKAGE = 'quad_offline'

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
    description='Offline lock-step runners (no ROS): the node graph cores in one loop.',
    license='Apache-2.0',
    entry_points={'console_scripts': [
        'make_fixtures = quad_offline.fixtures:main',
    ]},
)
