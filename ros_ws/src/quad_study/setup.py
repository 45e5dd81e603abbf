"""Install script of the quad_study package (ament_python)."""

import glob

from setuptools import find_packages, setup

PACKAGE = 'quad_study'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/campaigns', glob.glob('campaigns/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Quadrotor tracking maintainers',
    maintainer_email='maintainers@quadrotor-tracking.org',
    description='Offline studies over generated formations (no ROS).',
    license='Apache-2.0',
    entry_points={'console_scripts': [
        'formation_study = quad_study.formation_study:main',
    ]},
)
