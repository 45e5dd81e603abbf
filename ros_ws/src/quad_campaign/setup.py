"""Install script of the quad_campaign package (ament_python)."""

import glob

from setuptools import find_packages, setup

PACKAGE = 'quad_campaign'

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
    description='Experiment campaigns: thousands of seeded offline runs on Dask (no ROS).',
    license='Apache-2.0',
    entry_points={'console_scripts': [
        'campaign = quad_campaign.cli:main',
        'campaign_benchmark = quad_campaign.bench:main',
        'studies = quad_campaign.studies:main',
    ]},
)
