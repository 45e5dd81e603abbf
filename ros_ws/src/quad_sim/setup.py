"""Install script of the quad_sim package (ament_python)."""

from glob import glob

from setuptools import Extension, find_packages, setup

PACKAGE = 'quad_sim'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    # the RK4 kernel (quad_sim/_rk4.c); dynamics.py falls back to Python without it
    ext_modules=[Extension('quad_sim._rk4', ['quad_sim/_rk4.c'], optional=True,
                           extra_compile_args=['-ffp-contract=off'])],
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='Quadrotor tracking maintainers',
    maintainer_email='maintainers@quadrotor-tracking.org',
    description=(
        '6-DOF quadrotor simulator node (RK4, disturbances, failsafe) and the /clock source.'),
    license='Apache-2.0',
    entry_points={'console_scripts': [
        'sim_node = quad_sim.sim_node:main',
        'sim_clock = quad_sim.clock_node:main',
    ]},
)
