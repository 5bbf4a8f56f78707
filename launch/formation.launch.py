"""The formation graph as a ROS 2 launch file: the nodes ``auv-formation launch`` starts in
its processes mode (plant, leader, an observer and a controller per follower, recorder).

    ros2 launch auv_formation formation.launch.py bag:=runs/b1
    ros2 launch auv_formation formation.launch.py config:=/path/to/scenario.yaml bag:=runs/b2
    ros2 launch auv_formation formation.launch.py params_file:=/path/to/params.yaml

Arguments: ``config`` (scenario YAML; default the installed ``config/paper.yaml``), ``bag``
(the recorder's bag directory, new; required), ``executor`` (``events`` or ``single``), or
``params_file`` (a ROS params file from ``auv-formation params CONFIG --bag DIR --out FILE``;
it names the config, its overrides and the bag, so ``config`` and ``bag`` are not used): each
node then gets ``parameters=[params_file]`` and its namespace.
Which nodes run, with which arguments, comes from ``auv_formation.ros.graph_processes``,
which takes the node list from the project's own launcher, so both start the same graph.
The nodes end by themselves when the plant's run is over; the launch ends with them.
"""

from ament_index_python.packages import get_package_share_directory
from launch import LaunchContext, LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from auv_formation.config import load_config
from auv_formation.ros.graph_processes import (
    EXECUTORS,
    PACKAGE,
    graph_processes,
    params_file_processes,
    warm_kernel_cache,
)
from auv_formation.ros.topics import RUN_ID_ENV


def _nodes(context: LaunchContext) -> list[Node]:
    """The Node actions, once the launch arguments have values."""
    params_file = LaunchConfiguration("params_file").perform(context)
    executor = LaunchConfiguration("executor").perform(context)
    if params_file:
        run_id, processes = params_file_processes(params_file, executor)
        warm_kernel_cache()
        return [Node(package=PACKAGE, executable=p.executable, namespace=p.namespace,
                     parameters=[p.params_file], arguments=list(p.arguments),
                     additional_env={RUN_ID_ENV: run_id}, output="screen")
                for p in processes]
    config = LaunchConfiguration("config").perform(context)
    run_id, processes = graph_processes(config, LaunchConfiguration("bag").perform(context),
                                        executor)
    warm_kernel_cache(load_config(config))  # the stages of this configuration's kind
    return [Node(package=PACKAGE, executable=p.executable, arguments=list(p.arguments),
                 additional_env={RUN_ID_ENV: run_id}, output="screen")
            for p in processes]


def generate_launch_description() -> LaunchDescription:
    share = get_package_share_directory(PACKAGE)
    return LaunchDescription([
        DeclareLaunchArgument("config", default_value=f"{share}/config/paper.yaml",
                              description="scenario YAML"),
        DeclareLaunchArgument("bag", default_value="",
                              description="bag directory the recorder creates (required)"),
        DeclareLaunchArgument("executor", default_value="events", choices=list(EXECUTORS),
                              description="rclpy executor of every node"),
        DeclareLaunchArgument("params_file", default_value="",
                              description="ROS params file (auv-formation params); replaces "
                                          "config and bag"),
        OpaqueFunction(function=_nodes),
    ])
