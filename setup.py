"""Packaging for the rrr_redundancy ament_python package."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'rrr_redundancy'

data_files = [
    ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
    ('share/' + package_name, ['package.xml']),
    ('share/' + package_name + '/config', sorted(glob('config/*.yaml') + glob('config/*.xml'))),
    ('share/' + package_name + '/config/ros2_control', sorted(glob('config/ros2_control/*'))),
    ('share/' + package_name + '/config/security', sorted(glob('config/security/*'))),
]
launch_files = sorted(glob('launch/*'))
if launch_files:
    data_files.append(('share/' + package_name + '/launch', launch_files))

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*', 'benchmarks', 'benchmarks.*']),
    data_files=data_files,
    install_requires=['numpy', 'scipy', 'PyYAML', 'setuptools'],
    # DaskMap (rrr_redundancy.design.executors) runs the design search on a Dask cluster;
    # bag_recorder writes bags with rosbags, rrr-analyze reads them with mcap
    extras_require={'dask': ['dask', 'distributed'],
                    'bags': ['rosbags', 'mcap', 'mcap-ros2-support', 'matplotlib']},
    zip_safe=True,
    maintainer='rrr_redundancy maintainers',
    maintainer_email='maintainers@example.com',
    description=(
        'Planar kinematically redundant 3(P)RRR parallel robot: numerical '
        'core, redundancy strategies and ROS 2 node suite after Kotlarski '
        'et al., ICRA 2010.'
    ),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'rrr-accuracy-report = rrr_redundancy.study.report:main',
            'rrr-study = rrr_redundancy.study.cli:main',
            'rrr-design = rrr_redundancy.design.cli:main',
            'rrr-mock-run = rrr_redundancy.testing.run_mock:main',
            'rrr-analyze = rrr_redundancy.analysis.cli:main',
            'rrr-security-policy = rrr_redundancy.security.policy:main',
            'rrr_bringup = rrr_redundancy.nodes.bringup:main',
            'trajectory_planner = rrr_redundancy.nodes.trajectory_planner:main',
            'redundancy_manager = rrr_redundancy.nodes.redundancy_manager:main',
            'kinematics = rrr_redundancy.nodes.kinematics:main',
            'mock_driver = rrr_redundancy.nodes.mock_driver:main',
            'hardware_interface = rrr_redundancy.nodes.hardware_interface:main',
            'bag_recorder = rrr_redundancy.nodes.bag_recorder:main',
            'visualizer = rrr_redundancy.nodes.visualizer:main',
        ],
    },
)
