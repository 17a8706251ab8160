"""Start the four drill_twin nodes with the package configuration (ROS 2 Jazzy).

    ros2 launch drill_twin twin.launch.py                       # realtime, 100 Hz, until Ctrl-C
    ros2 launch drill_twin twin.launch.py clock_mode:=lockstep duration_s:=60.0
    ros2 launch drill_twin twin.launch.py scenario:=paper_pi_compensation
    ros2 launch drill_twin twin.launch.py namespace:=rig2 params_file:=/path/to/my.yaml
    ros2 launch drill_twin twin.launch.py record:=true bag_dir:=bags/my_run

With ``scenario:=NAME_OR_FILE`` the scenario's parameters are resolved exactly as the project's
launcher (``drill-twin run``) resolves them, through the same package code.
"""
import os
import tempfile

import yaml
from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

NODES = ('plant', 'top_drive', 'friction_compensator', 'controller')


def _nodes(context, *args, **kwargs):
    share = get_package_share_directory('drill_twin')
    namespace = LaunchConfiguration('namespace').perform(context)
    params_file = LaunchConfiguration('params_file').perform(context) or os.path.join(share, 'config', 'twin.yaml')
    scenario = LaunchConfiguration('scenario').perform(context)
    params = [params_file]
    if scenario:
        from drill_twin.core.config import load_scenario, resolve, ros_parameter_file
        path = scenario if os.path.exists(scenario) else os.path.join(share, 'scenarios', scenario + '.yaml')
        records = resolve(params_file, load_scenario(path))
        out = tempfile.NamedTemporaryFile('w', suffix='.yaml', prefix='drill_twin_', delete=False)
        yaml.safe_dump(ros_parameter_file(records, namespace), out)
        out.close()
        params = [out.name]
    else:
        overrides = {}
        for name in ('clock_mode', 'rate_hz', 'duration_s'):
            value = LaunchConfiguration(name).perform(context)
            if value:
                overrides[name] = value if name == 'clock_mode' else float(value)
        if overrides:
            params.append(overrides)
    nodes = [Node(package='drill_twin', executable=n, name=n, namespace=namespace, parameters=params,
                  output='screen', emulate_tty=True) for n in NODES]
    if LaunchConfiguration('record').perform(context).lower() in ('true', '1', 'yes'):
        bag_dir = LaunchConfiguration('bag_dir').perform(context)
        nodes.append(Node(package='drill_twin', executable='recorder', name='recorder', namespace=namespace,
                          parameters=params + [{'bag_dir': bag_dir}], output='screen', emulate_tty=True))
    return nodes


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument('namespace', default_value='drill', description='namespace of this twin'),
        DeclareLaunchArgument('params_file', default_value='',
                              description='ROS 2 parameter file (default: share/drill_twin/config/twin.yaml)'),
        DeclareLaunchArgument('scenario', default_value='',
                              description='scenario name (share/drill_twin/scenarios) or file'),
        DeclareLaunchArgument('clock_mode', default_value='', description='realtime | lockstep'),
        DeclareLaunchArgument('rate_hz', default_value='', description='exchange rate [Hz]'),
        DeclareLaunchArgument('duration_s', default_value='', description='simulated seconds (0: until stopped)'),
        DeclareLaunchArgument('record', default_value='false', description='also start a recorder'),
        DeclareLaunchArgument('bag_dir', default_value='bags/launch', description='where the recorder writes'),
        OpaqueFunction(function=_nodes),
    ])
