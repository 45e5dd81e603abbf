"""Install script of the quad_estimator package (ament_python)."""

from glob import glob

from setuptools import Extension, find_packages, setup

PACKAGE = 'quad_estimator'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    # the estimator kernel (quad_estimator/_smc.c); smc.py falls back to Python without it
    ext_modules=[Extension('quad_estimator._smc', ['quad_estimator/_smc.c'],
                           optional=True, extra_compile_args=['-ffp-contract=off'])],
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
        'Chapter 4 distributed sliding-mode estimators of the virtual leader.'),
    license='Apache-2.0',
    entry_points={'console_scripts': [
        'estimator_node = quad_estimator.estimator_node:main',
    ]},
)
