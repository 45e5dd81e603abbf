"""Install script of the quad_bench package (ament_python)."""

import glob

from setuptools import find_packages, setup

PACKAGE = 'quad_bench'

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
    description='Benchmarks, their relay nodes, the scaling and free-running benchmarks, the '
                'fault matrix.',
    license='Apache-2.0',
    entry_points={'console_scripts': [
        'benchmark = quad_bench.benchmark:main',
        'bench_relay = quad_bench.benchmark:relay_main',
        'bench_agent_relay = quad_bench.relay:main',
        'fault_matrix = quad_bench.fault_matrix:main',
    ]},
)
