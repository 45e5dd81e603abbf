"""Install script of the quad_core package (ament_python)."""

from glob import glob

from setuptools import find_packages, setup

from quad_core.kernels import extensions     # (this source tree's: the kernels' build rule)

PACKAGE = 'quad_core'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    # the jets and numpy's BLAS pointers, compiled (C declarations other kernels cimport:
    # the .pxd files installed with them), the odometry's wire conversion
    ext_modules=extensions(PACKAGE, ['jets', 'blas', 'wire_kernel']),
    package_data={PACKAGE: ['*.pxd', 'vehicles/*.yaml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', glob('config/*.yaml')),
        ('share/' + PACKAGE + '/vehicles', glob(PACKAGE + '/vehicles/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='Quadrotor tracking maintainers',
    maintainer_email='maintainers@quadrotor-tracking.org',
    description=(
        'Shared math (rotations, jets, trajectories, state), message '
        'conversions, QoS profiles and node helpers.'),
    license='Apache-2.0',
    entry_points={'console_scripts': []},
)
