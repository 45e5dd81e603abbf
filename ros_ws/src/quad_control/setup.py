"""Install script of the quad_control package (ament_python)."""

from glob import glob

from setuptools import find_packages, setup

try:        # (built before this package: its kernels' build rule, quad_core.kernels)
    from quad_core.kernels import extensions
except ImportError:         # (colcon's --dry-run on a fresh workspace)
    def extensions(package, names):
        """Return no extension (quad_core is not built yet: nothing is being built)."""
        return []

PACKAGE = 'quad_control'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    # the Chapter 2 law's and the reference filter's kernels, compiled (they run interpreted
    # where they are not)
    ext_modules=extensions(PACKAGE, ['lqr_kernel', 'kalman_kernel']),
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
