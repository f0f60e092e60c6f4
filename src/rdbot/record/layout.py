"""The Foxglove layout that opens a recording (or the live view) at once: docs/foxglove-layout.json.

    python -m rdbot.record.layout > docs/foxglove-layout.json    # after changing a topic

A 3D panel in the map frame (plan, inflated grid, markers, the estimate and its error disc,
the planned path, the four ranges and, in simulation, the truth), plots of the localisation
error, battery and speed, the mission's state over time, the camera's pictures with the markers
found in them (when the vision path runs on pictures), the log and the queue.
"""

from __future__ import annotations

import foxglove.layouts as fl

from rdbot.record import topics as t
from rdbot.record.picture import MAP


def _plot(title: str, *series: tuple[str, str]) -> fl.PlotPanel:
    return fl.PlotPanel(title=title, config=fl.PlotConfig(
        paths=[fl.PlotSeries(value=value, label=label) for value, label in series], show_legend=True))


def layout() -> fl.Layout:
    """The layout, built from the recording's topic names."""
    shown: dict[str, fl.BaseRendererTopicSettings] = {
        topic: fl.BaseRendererGridTopicSettings(visible=True) for topic in (t.WALLS, t.INFLATED)}
    shown |= {topic: fl.BaseRendererSceneUpdateTopicSettings(visible=True)
              for topic in (t.MARKERS, t.ESTIMATE, t.SIGHTINGS, t.SIM_TRUTH)}
    shown[t.PATH] = fl.BaseRendererPosesTopicSettings(visible=True)
    shown[t.RANGES] = fl.BaseRendererLaserScanTopicSettings(visible=True)
    three_d = fl.ThreeDeePanel(title="R.D in the map frame", config=fl.ThreeDeeConfig(
        fixed_frame=MAP, follow_tf=MAP, follow_mode="follow-none", topics=shown))
    plots = fl.SplitContainer(direction="column", items=[
        fl.SplitItem(content=_plot("localisation", (f"{t.STATUS}.uncertainty_m", "1-sigma error, m"),
                                   (f"{t.SIM_STATUS}.nearest_person_m", "nearest person, m"))),
        fl.SplitItem(content=_plot("battery and speed", (f"{t.STATUS}.battery", "battery, %"),
                                   (f"{t.SIM_STATUS}.speed_mps", "true speed, m/s"))),
        fl.SplitItem(content=fl.StateTransitionsPanel(title="mission", config=fl.StateTransitionsConfig(
            paths=[fl.StateTransitionsSeries(value=f"{t.STATUS}.state", label="state")]))),
    ])
    log = fl.LogPanel(title="log", config=fl.LogConfig(topic_to_render=t.LOG))
    queue = fl.RawMessagesPanel(title="queue", config=fl.RawMessagesConfig(topic_path=t.QUEUE))
    outlines = {t.CAMERA_ANNOTATIONS: fl.ImageAnnotationSettings(visible=True)}
    camera = fl.ImagePanel(title="camera (frames mode)", config=fl.ImageConfig(
        image_mode=fl.ImageModeConfig(image_topic=t.CAMERA_IMAGE, annotations=outlines)))
    side = fl.SplitContainer(direction="column", items=[fl.SplitItem(proportion=2, content=camera),
                                                        fl.SplitItem(proportion=2, content=log),
                                                        fl.SplitItem(content=queue)])
    return fl.Layout(content=fl.SplitContainer(direction="row", items=[
        fl.SplitItem(proportion=3, content=three_d),
        fl.SplitItem(proportion=2, content=plots),
        fl.SplitItem(proportion=2, content=side),
    ]))


def layout_json() -> str:
    """The layout as the JSON text Foxglove imports (indented, one trailing newline)."""
    import json

    return json.dumps(json.loads(layout().to_json()), indent=2) + "\n"


if __name__ == "__main__":
    print(layout_json(), end="")
