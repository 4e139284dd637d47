"""docs/ros2.md and the shipped rviz2 configuration name the bridge's topics as ``ros2_bridge.topics`` has them."""

from __future__ import annotations

import pathlib
import re

import yaml

from ros2_bridge import topics
from ros2_bridge.wire import fully_qualified

ROOT = pathlib.Path(__file__).resolve().parents[1]
ALL = (*topics.FORWARDED, *topics.DERIVED, *topics.INPUTS)
NAMES = {fully_qualified("/lagr", t.ros_name): t.typename for t in ALL}


def _rviz_topics(node) -> list[str]:
    if isinstance(node, dict):
        found = [node["Topic"]["Value"]] if isinstance(node.get("Topic"), dict) else []
        return found + [t for value in node.values() for t in _rviz_topics(value)]
    if isinstance(node, list):
        return [t for value in node for t in _rviz_topics(value)]
    return []


def test_the_ros2_page_lists_every_topic_with_its_type_and_no_other():
    table = [line for line in (ROOT / "docs" / "ros2.md").read_text().splitlines() if line.startswith("| `/")]
    documented = {}
    for row in table:
        names_cell, type_cell = row.split("|")[1:3]
        typename = re.search(r"`([a-z0-9_]+/msg/[A-Za-z]+)`", type_cell).group(1)
        for name in re.findall(r"`(/[^`]+)`", names_cell):
            documented[name] = typename
    assert documented == NAMES


def test_the_rviz2_configuration_shows_only_topics_the_bridge_publishes_and_sends_its_goal_pose():
    config = yaml.safe_load((ROOT / "deploy" / "rviz" / "lagr.rviz").read_text())
    shown = _rviz_topics(config["Visualization Manager"]["Displays"])
    published = {fully_qualified("/lagr", t.ros_name) for t in (*topics.FORWARDED, *topics.DERIVED)}
    assert shown and set(shown) <= published, set(shown) - published
    tools = {tool["Class"]: tool for tool in config["Visualization Manager"]["Tools"]}
    assert tools["rviz_default_plugins/SetGoal"]["Topic"]["Value"] == fully_qualified("/lagr", topics.GOAL.ros_name)
    best_effort = {fully_qualified("/lagr", t.ros_name) for t in ALL if not t.reliable}
    for display in config["Visualization Manager"]["Displays"]:
        if isinstance(display.get("Topic"), dict):
            topic = display["Topic"]
            assert topic["Durability Policy"] == "Volatile", f"{topic['Value']}: the bridge keeps no history"
            assert (topic["Reliability Policy"] == "Best Effort") == (topic["Value"] in best_effort), topic["Value"]
