"""The packaged Foxglove layout parses and names only what a run's bag has (no DDS)."""

from __future__ import annotations

import json

from ship_bringup.scenario import load_scenario, packaged_scenarios
from ship_recorder import frames
from ship_recorder.run_topics import PUBLISHED_BY, resolve


def panels_of(node) -> list[str]:
    if isinstance(node, str):
        return [node]
    return panels_of(node["first"]) + panels_of(node["second"])


def load() -> dict:
    return json.loads(frames.foxglove_layout_path().read_text())


def test_layout_is_a_foxglove_layout():
    layout = load()
    assert set(layout) >= {"configById", "layout", "globalVariables", "userNodes", "playbackConfig"}
    assert sorted(panels_of(layout["layout"])) == sorted(layout["configById"])
    kinds = [panel.split("!")[0] for panel in layout["configById"]]
    assert kinds.count("3D") == 1 and kinds.count("Plot") >= 3


def test_layout_names_only_topics_a_run_records():
    """The recorder of a run with a controller: the plant's and the controller's topics and the frames'."""
    recorded = {resolve(t) for node in ("plant", "controller") for t in PUBLISHED_BY[node]}
    recorded |= set(frames.frame_topics("/ship"))
    named = frames.layout_topics(load())
    assert named <= recorded, named - recorded
    assert {
        "/ship/visualization/path",
        "/ship/visualization/hull",
        "/ship/control/analysis",
    } <= named


def test_3d_panel_follows_the_flu_body_frame():
    (view,) = [c for panel, c in load()["configById"].items() if panel.startswith("3D!")]
    assert view["followTf"] == frames.flu_frame_id("base_link_frd") == "base_link"
    assert view["layers"]["grid"]["frameId"] == frames.enu_frame_id("world_ned") == "world"


def test_plotted_analysis_values_are_roll_path_and_qu_in_every_shipped_scenario():
    """data[i] of control/analysis is labels[i] (controller: stamp_s, Q^c and Q^u (6 each), then each
    constraint's name and its rate)."""
    layout = load()
    indices = {
        int(p["value"].split("[")[1].rstrip("]"))
        for c in layout["configById"].values()
        for p in c.get("paths", [])
        if p["value"].startswith("/ship/control/analysis.data[")
    }
    assert indices == {10, 13, 14, 15, 16}
    wrench = ["fx", "fy", "fz", "mx", "my", "mz"]
    checked = 0
    for name in packaged_scenarios():
        controller = load_scenario(name).parameters.get("controller")
        if controller is None or "baseline" in controller:  # the layout plots the Udwadia-Kalaba's
            continue
        checked += 1
        names = controller["constraints"]["names"]
        if controller.get("path", {}).get("curve"):  # the path group's constraints follow the user's
            names = names + ["path", "heading", "speed"]
        if "path" not in names:  # a station keeper (north, east, heading, roll): the layout is a sailor's
            continue
        labels = ["stamp_s"] + [f"{part}_{c}" for part in ("constraint", "uncertainty") for c in wrench]
        labels += [f"{n}{s}" for n in names for s in ("", "_rate")]
        assert [labels[i] for i in sorted(indices)] == [
            "uncertainty_mx",
            "roll",
            "roll_rate",
            "path",
            "path_rate",
        ], name
    assert checked >= 4
