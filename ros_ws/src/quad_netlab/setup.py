"""Install script of the quad_netlab package (ament_python)."""

from setuptools import find_packages, setup

PACKAGE = 'quad_netlab'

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
    description='The network lab: the formation across network namespaces on one machine.',
    license='Apache-2.0',
    entry_points={'console_scripts': [
        'multihost = quad_netlab.multihost:main',
        'linkem = quad_netlab.linkem:main',
    ]},
)
