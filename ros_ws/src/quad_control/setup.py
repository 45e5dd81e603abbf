"""Install script of the quad_control package (ament_python)."""

from glob import glob

from setuptools import Extension, find_packages, setup

PACKAGE = 'quad_control'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    # the Chapter 2 law (quad_control/_lqr.c); lqr.py falls back to Python without it
    ext_modules=[Extension('quad_control._lqr', ['quad_control/_lqr.c'], optional=True,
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
        'Chapter 2 LQR tracking and Chapter 3 robust adaptive controllers and '
        'the controller node.'),
    license='Apache-2.0',
    entry_points={'console_scripts': [
        'controller_node = quad_control.controller_node:main',
    ]},
)
