from glob import glob

from setuptools import find_packages, setup

package_name = 'velcro_controller'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Velcro peeling maintainers',
    maintainer_email='velcro-peeling@example.com',
    description='Peeling planner and tautness force loop (Pinocchio IK, Ruckig).',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'planner_node = velcro_controller.planner_node:main',
            'force_loop_node = velcro_controller.force_loop_node:main',
        ],
    },
)
