"""The graph of a scenario for a full ROS 2 install: `ros2 launch ship_bringup ship_sim.launch.py`.

    ros2 launch ship_bringup ship_sim.launch.py scenario:=paper_uncertain_compensated
    ros2 launch ship_bringup ship_sim.launch.py scenario:=my.yaml out_dir:=runs/mine duration:=20

The same nodes, parameters and order as `ship-sim run` (ship_bringup.plan.graph_plan; kept
in step by test_launch_file), on the shell's ROS_DOMAIN_ID.  What ship-sim does around a
run is not here: no domain of its own, no checks of the scenario before it starts, no
analysis afterwards (`ship-sim analyze OUT_DIR/bag`).  When the plant ends (its duration,
or a fault), launch stops the others; the recorder gets 30 s after SIGINT to close its bag.
"""

from pathlib import Path

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from ship_bringup.plan import default_out_dir, graph_plan
from ship_bringup.scenario import load_scenario

# SIGINT, then SIGTERM after this many seconds: the recorder drains its queue first
# (ship_bringup.runner.STOP_TIMEOUTS).
RECORDER_SIGTERM_TIMEOUT = "30"


def _nodes(context):
    scenario = load_scenario(LaunchConfiguration("scenario").perform(context))
    out_dir = LaunchConfiguration("out_dir").perform(context) or str(default_out_dir(scenario))
    duration = LaunchConfiguration("duration").perform(context)
    plan = graph_plan(scenario, Path(out_dir), float(duration) if duration else None)
    actions = []
    for planned in plan:
        node = Node(
            package=planned.package,
            executable=planned.executable,
            name=planned.name,
            namespace=planned.namespace,
            parameters=[str(planned.params_file), planned.overrides],
            output="screen",
            **({"sigterm_timeout": RECORDER_SIGTERM_TIMEOUT} if planned.name == "recorder" else {}),
        )
        actions.append(node)
        if planned.name == "plant":  # the plant's end is the run's end, as in ship-sim run
            shutdown = EmitEvent(event=Shutdown(reason="the plant ended"))
            actions.append(RegisterEventHandler(OnProcessExit(target_action=node, on_exit=[shutdown])))
    return actions


def generate_launch_description():
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "scenario",
                default_value="paper_uncertain_compensated",
                description="a packaged scenario's name (ship-sim list) or a scenario file",
            ),
            DeclareLaunchArgument(
                "out_dir", default_value="", description="the run's folder (default runs/<scenario>-<time>)"
            ),
            DeclareLaunchArgument(
                "duration", default_value="", description="simulated seconds (default: the scenario's)"
            ),
            OpaqueFunction(function=_nodes),
        ]
    )
