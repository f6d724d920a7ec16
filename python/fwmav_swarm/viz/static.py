"""Self-contained HTML export (meshcat's static export, built without a server).

A `SceneBuffer` keeps meshcat commands in the same scene tree a meshcat server keeps
(`meshcat.servers.tree`: per node the latest object, its properties, transform and animation), and
`html()` writes what meshcat's `Visualizer.static_html()` writes: the viewer bundle
(`meshcat/viewer/dist/main.min.js`, three.js included) inlined in a <script>, followed by the scene's
commands as msgpack. Differences from meshcat's own export: the commands are decoded and applied in
order, synchronously (meshcat's export wraps each in an asynchronous `fetch` of a data: URL), the
file gets a title, and the overlay of viz.overlay (legend, simulated-time readout) is drawn over it.
Nothing is fetched from the network: the file opens offline.
"""
from __future__ import annotations

import base64
import html as _html
import os
from pathlib import Path
from ..files import write_atomic

VIEWER_JS = Path(os.path.dirname(__import__("meshcat").__file__)) / "viewer" / "dist" / "main.min.js"


def _split(path: str) -> list[str]:
    return [p for p in path.split("/") if p]


class SceneBuffer:
    """Collects meshcat commands like a meshcat server does (same tree, same replay order)."""

    def __init__(self):
        from meshcat.servers.tree import SceneTree
        self.tree = SceneTree()

    def apply(self, cmd: dict, packed: bytes | None = None) -> None:
        from meshcat.servers.tree import SceneTree, find_node
        from .scene import pack
        data = packed if packed is not None else pack(cmd)
        kind, path = cmd["type"], _split(cmd.get("path", ""))
        node = find_node(self.tree, path)
        if kind == "set_object":
            node.object, node.properties = data, []
        elif kind == "set_transform":
            node.transform = data
        elif kind == "set_property":
            node.properties.append(data)
        elif kind == "set_animation":
            node.animation = data
        elif kind == "delete":
            if path:
                parent = find_node(self.tree, path[:-1])
                parent.pop(path[-1], None)
            else:
                self.tree = SceneTree()
        else:
            raise ValueError(f"unknown meshcat command type {kind!r}")

    def extend(self, cmds) -> None:
        for c in cmds:
            self.apply(c)

    def messages(self) -> list[bytes]:
        """The packed commands in the order a meshcat server replays them to a new browser."""
        from meshcat.servers.tree import walk
        out = []
        for node in walk(self.tree):
            if node.object is not None:
                out.append(node.object)
            out.extend(node.properties)
            if node.transform is not None:
                out.append(node.transform)
            if node.animation is not None:
                out.append(node.animation)
        return out

    def html(self, title: str = "fwmav-swarm") -> str:
        return static_html(self.messages(), title)


_TEMPLATE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>body {{ margin: 0; }} #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}{overlay_css}</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>
{viewer_js}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var fwmav_commands = [
{commands}
];
for (var k = 0; k < fwmav_commands.length; k++) {{
  var s = atob(fwmav_commands[k]), b = new Uint8Array(s.length);
  for (var i = 0; i < s.length; i++) b[i] = s.charCodeAt(i);
  viewer.handle_command_bytearray(b);
}}
fwmav_commands = null;
</script>
<script>{overlay_js}</script>
</body>
</html>
"""


def static_html(messages: list[bytes], title: str = "fwmav-swarm") -> str:
    js = VIEWER_JS.read_text(encoding="utf-8")
    cmds = ",\n".join(f'"{base64.b64encode(m).decode("ascii")}"' for m in messages)
    from .overlay import OVERLAY_CSS, OVERLAY_JS
    return _TEMPLATE.format(title=_html.escape(title), viewer_js=js.replace("</script", "<\\/script"), commands=cmds,
                            overlay_css=OVERLAY_CSS, overlay_js=OVERLAY_JS)


def write_html(path: str | Path, text: str) -> Path:
    """Writes atomically (temp file beside the target, then rename)."""
    path = Path(path)
    write_atomic(path, text)
    return path
