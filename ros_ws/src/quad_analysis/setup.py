"""Install script of the quad_analysis package (ament_python)."""

from setuptools import find_packages, setup

PACKAGE = 'quad_analysis'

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
    description=('Analysis of runs: bags read into arrays, metrics, figures, reports (no rclpy, '
                 'flies nothing).'),
    license='Apache-2.0',
)
