"""The node's launch file, run without ROS's launch packages.

``launch`` and ``launch_ros`` are not among the ROS wheels this project installs. The file's
own logic (reading the params file for the node in its namespace, passing ROS's own parameters
on, ``record`` over the file) is run here with the few launch classes it names replaced by
recording stand-ins: ``LaunchConfiguration(name).perform(context)`` reads the context's
``launch_configurations`` (where launch keeps the arguments, and ``PushRosNamespace`` the
namespace it pushed, ``ros_namespace``), ``Node(**kw)`` returns its keywords. Every name it
imports from this package must exist (an import error would stop ``ros2 launch``).
"""

import ast
import importlib.util
import sys
import types
from pathlib import Path

import pytest

from gear_vibration_sim import params
from gear_vibration_sim.errors import ParameterError

ROOT = Path(__file__).resolve().parents[1]
LAUNCH_FILE = ROOT / "launch" / "gear_vibration.launch.py"


class _Configuration:
    def __init__(self, name):
        self.name = name

    def perform(self, context):
        return context.launch_configurations[self.name]


def _recorded(*args, **kwargs):
    return args, kwargs


@pytest.fixture
def launch_file(monkeypatch):
    """The launch file's module, its launch imports served by stand-ins."""
    stand_ins = {
        "launch": {"LaunchDescription": _recorded},
        "launch.actions": {"DeclareLaunchArgument": _recorded, "OpaqueFunction": _recorded},
        "launch.substitutions": {"LaunchConfiguration": _Configuration,
                                 "PathJoinSubstitution": _recorded},
        "launch_ros": {}, "launch_ros.actions": {"Node": lambda **kw: kw},
        "launch_ros.substitutions": {"FindPackageShare": _recorded}}
    for name, attributes in stand_ins.items():
        monkeypatch.setitem(sys.modules, name, types.SimpleNamespace(**attributes))
    spec = importlib.util.spec_from_file_location("gear_vibration_launch", LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _run(module, path, namespace="", record="", pushed=None):
    arguments = {"params_file": str(path), "namespace": namespace, "record": record}
    if pushed is not None:
        arguments["ros_namespace"] = pushed   # what a PushRosNamespace around it leaves
    (node,) = module._node(types.SimpleNamespace(launch_configurations=arguments))
    (values,) = node["parameters"]
    return node, values


def test_declares_the_arguments_it_reads():
    tree = ast.parse(LAUNCH_FILE.read_text())
    calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call)]
    declared = {ast.literal_eval(c.args[0]) for c in calls
                if getattr(c.func, "id", None) == "DeclareLaunchArgument"}
    read = {ast.literal_eval(c.args[0]) for c in calls
            if getattr(c.func, "id", None) == "LaunchConfiguration"}
    assert declared == read == {"namespace", "params_file", "record"}


def test_the_shipped_config_reaches_the_node_as_its_values(launch_file):
    node, values = _run(launch_file, ROOT / "config" / "gear_vibration.yaml")
    assert node["executable"] == "gear_vibration_node" and node["name"] == params.NODE_NAME
    assert values == params.load_yaml(ROOT / "config" / "gear_vibration.yaml")
    assert set(values) == set(params.SCHEMA)
    _, recording = _run(launch_file, ROOT / "config" / "gear_vibration.yaml", record="true")
    assert recording == {**values, "record": True}


def test_a_namespaced_section_applies_in_its_namespace_with_ros_own_values(launch_file,
                                                                           tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text("/**:\n  ros__parameters: {use_sim_time: true, speed_rpm: 800.0}\n"
                    "/gearbox1/gear_vibration:\n  ros__parameters: {speed_rpm: 900.0}\n")
    _, values = _run(launch_file, path, namespace="/gearbox1")
    assert values == {"use_sim_time": True, "speed_rpm": 900.0}
    _, values = _run(launch_file, path, namespace="gearbox2")
    assert values == {"use_sim_time": True, "speed_rpm": 800.0}
    _, values = _run(launch_file, path, pushed="/gearbox1")
    assert values == {"use_sim_time": True, "speed_rpm": 900.0}
    _, values = _run(launch_file, path, namespace="/other", pushed="/gearbox1")   # absolute
    assert values == {"use_sim_time": True, "speed_rpm": 800.0}


def test_a_bad_value_stops_the_launch_with_the_reason(launch_file, tmp_path):
    """The file's values are typed as read and their ranges checked before the node starts
    (an outside review: with the ranges left to the node, the launch started it)."""
    path = tmp_path / "p.yaml"
    path.write_text("gear_vibration:\n  ros__parameters: {speed_rpm: -5.0}\n")
    with pytest.raises(ParameterError, match="1 ≤ speed_rpm ≤ 20000 rpm"):
        _run(launch_file, path)


def test_a_file_that_sets_nothing_for_the_node_stops_the_launch_naming_the_section(
        launch_file, tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text("gear_vibraton:\n  ros__parameters: {speed_rpm: 900.0}\n")
    with pytest.raises(ParameterError, match="a misspelling of 'gear_vibration'") as err:
        _run(launch_file, path)
    assert str(path) in str(err.value) and "'--params'" in str(err.value)
