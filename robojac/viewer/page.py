"""The control page: the meshcat scene with robojac's control panel beside it.

The served page (``/static/``) loads meshcat's viewer (``main.min.js``, three.js inside) into
the right-hand pane and ``/robojac/control.js`` builds the panel on the left from the control
channel's ``init`` message (see :mod:`robojac.viewer.control`):

* a slider per degree of freedom (``<input type="range" data-joint="NAME">``, the joint's
  limits, -pi..pi for continuous joints), its value as an editable number
  (``data-joint-value``), and the mimic followers' sliders (disabled, moved by their leader);
* readouts (``data-readout="rank"`` ... ``"rpy"``), the numbers of ``robojac singularity``;
* overlay toggles (``data-overlay="screws"`` ...);
* the IK target: fields ``data-ik="x"`` ... ``"yaw"``, a ``data-ik="solve"`` button, a
  ``data-ik="status"`` line, and a handle in the scene (the sphere at the target) to drag;
* ``data-action="copy"`` (the pose as ``robojac --q`` text, also shown in ``data-q-text``) and
  ``data-action="reset"`` (back to the start pose).

Everything is served by the viewer itself (no network needed). ``?panel=0`` shows the scene
alone, full-size (the browser tests' and the README's scene screenshots use it).
"""

from __future__ import annotations

import html
import json
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from robojac.viewer.viewer import Viewer

_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>robojac · {title}</title>
<link rel="stylesheet" href="/robojac/control.css{query}">
</head>
<body>
<aside id="robojac-panel" aria-label="robojac control panel"></aside>
<div id="meshcat-pane"></div>
<script src="/static/main.min.js{query}"></script>
<script>window.ROBOJAC = {config};</script>
<script src="/robojac/control.js{query}"></script>
</body>
</html>
"""


def control_page(viewer: Viewer) -> str:
    """The HTML of the served page of ``viewer`` (its token in every URL it loads)."""
    token = viewer.token
    query = f"?token={token}" if token else ""
    config = {"token": token, "robot": viewer.robot.name}
    # json in a <script>: "</" must not close the element
    script = json.dumps(config).replace("</", "<\\/")
    return _PAGE.format(title=html.escape(viewer.robot.name), query=query, config=script)
