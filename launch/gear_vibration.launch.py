"""Launch the gear_vibration node.

    ros2 launch gear_vibration_sim gear_vibration.launch.py [namespace:=/gearbox1]
        [params_file:=my.yaml] [record:=true]

``params_file`` (default: the installed ``config/gear_vibration.yaml``) is read with
``gear_vibration_sim.params.load_yaml`` for the node in ``namespace`` (below the namespace a
``PushRosNamespace`` around the include pushed, unless absolute; the sections that apply to
it, ``/**``, ``gear_vibration``, ``/gearbox1/gear_vibration`` ..., merged in file order as rcl
merges them) and handed to the node as values; ``record``, when given, sets the parameter of
the same name over the file's value. The launch stops with the reason when the file cannot be
read, does not parse, is empty, sets nothing for the node (saying why), names unknown
parameters (each with the closest known name) or holds a bad value.
"""

from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

from gear_vibration_sim.params import NODE_NAME, defaults, load_ros_own, load_yaml, updated
from launch import LaunchDescription


def _node(context):
    path = LaunchConfiguration("params_file").perform(context)
    namespace = LaunchConfiguration("namespace").perform(context)
    if not namespace.startswith("/"):   # inside a PushRosNamespace, as launch_ros's Node does
        namespace = f"{context.launch_configurations.get('ros_namespace', '')}/{namespace}"
    # use_sim_time etc. passed on to ROS beside the node's own
    own = load_yaml(path, NODE_NAME, namespace)
    updated(defaults(), own)                    # a bad value (its range) stops the launch here
    values = {**load_ros_own(path, NODE_NAME, namespace), **own}
    record = LaunchConfiguration("record").perform(context).lower()
    if record:   # given on the command line: overrides the file's value
        values["record"] = record == "true"
    return [Node(package="gear_vibration_sim", executable="gear_vibration_node",
                 name=NODE_NAME, namespace=LaunchConfiguration("namespace"),
                 parameters=[values], output="screen", emulate_tty=True)]


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("namespace", default_value="",
                              description="namespace of the node and its relative topics"),
        DeclareLaunchArgument(
            "params_file",
            default_value=PathJoinSubstitution([FindPackageShare("gear_vibration_sim"),
                                                "config", "gear_vibration.yaml"]),
            description="parameters YAML (gear_vibration: ros__parameters: ...)"),
        DeclareLaunchArgument("record", default_value="", choices=["", "true", "false"],
                              description="record every published topic to MCAP "
                                          "(default: the params file's value)"),
        OpaqueFunction(function=_node),
    ])
