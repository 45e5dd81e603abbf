"""Install script of the quad_bringup package (ament_python)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'quad_bringup'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', glob('config/*.yaml') + glob('config/*.json')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Quadrotor tracking maintainers',
    maintainer_email='maintainers@quadrotor-tracking.org',
    description=(
        'Scenario configs, graph descriptions, the harness that runs them, the flights and '
        'their report commands.'),
    license='Apache-2.0',
    entry_points={'console_scripts': [
        'chapter2 = quad_bringup.chapter2:main',
        'offline = quad_bringup.offline_cli:main',
        'node_group = quad_bringup.group:main',
        'formation_flight = quad_bringup.formation_flight:main',
        'live_view = quad_bringup.live_view:main',
        'report = quad_bringup.reports:main',
        'chapter3 = quad_bringup.chapter3:main',
        'chapter3_report = quad_bringup.reports:chapter3_main',
    ]},
)
