"""Offline meshcat: a recorder that needs no server, and the self-contained pages it writes.

:func:`offline_visualizer` records the meshcat commands without any server, port or
subprocess; ``static_html()`` then returns a self-contained page (meshcat's
``main.min.js``, which bundles three.js, is inlined) that works with no network, exactly
like meshcat's own ``Visualizer.static_html()``.
"""

from __future__ import annotations

import base64
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import meshcat
import umsgpack
from meshcat.servers.tree import SceneTree, find_node, walk

__all__ = [
    "HIDE_CONTROLS",
    "OfflineWindow",
    "html_page",
    "iframe_html",
    "offline_visualizer",
    "write_html",
]


class OfflineWindow:
    """A stand-in for meshcat's ``ViewerWindow`` that records commands instead of sending.

    It keeps the scene tree with the same semantics as meshcat's server (a later
    ``set_object`` on a path replaces the earlier one) and :meth:`get_scene` renders
    the same self-contained HTML as the server's ``get_scene`` reply, so
    ``meshcat.Visualizer(window=OfflineWindow()).static_html()`` works with no server,
    no port and no subprocess.

    Attributes:
        tree: The recorded scene tree.
        overlay: HTML put in the page beside the 3D pane (the legend of
            :func:`~pinuam.viz.meshcat.legend.set_legend`; empty: none).
    """

    def __init__(self) -> None:
        """An empty scene."""
        self.tree = SceneTree()
        self.overlay = ""
        self.web_url = None
        self.server_proc = None

    def send(self, command: Any) -> None:
        """Record one meshcat command (``SetObject``, ``SetTransform``, ...).

        Raises:
            ValueError: a command type that has no meaning offline.
        """
        data = command.lower()
        cmd = data["type"]
        path = [p for p in data["path"].split("/") if p]
        # single-precision floats: the page is for display (halves the matrices' size)
        packed = umsgpack.packb(data, force_float_precision="single")
        if cmd == "delete":
            if path:
                parent = find_node(self.tree, path[:-1])
                parent.pop(path[-1], None)
            else:
                self.tree = SceneTree()
            return
        node = find_node(self.tree, path)
        if cmd == "set_transform":
            node.transform = packed
        elif cmd == "set_object":
            node.object = packed
            node.properties = []
        elif cmd == "set_property":
            node.properties.append(packed)
        elif cmd == "set_animation":
            node.animation = packed
        else:
            raise ValueError(f"meshcat command {cmd!r} is not supported offline")

    def get_scene(self) -> str:
        """The scene as one self-contained HTML page (three.js inlined, works offline)."""
        blobs = []
        for node in walk(self.tree):
            if node.object is not None:
                blobs.append(node.object)
            blobs.extend(node.properties)
            if node.transform is not None:
                blobs.append(node.transform)
            if node.animation is not None:
                blobs.append(node.animation)
        return html_page(blobs, self.overlay)

    def close(self) -> None:
        """Nothing to release."""


#: meshcat widens an orthographic camera to the window by moving its right edge only;
#: this keeps the picture centred (the drawing fits any window wider than framed for).
#: It also sizes the picture to the pane, not the window (meshcat's default height is the
#: window's), so that a legend strip under the pane hides nothing.
_CENTRE_ORTHOGRAPHIC = """(function () {
  var resize = viewer.set_3d_pane_size.bind(viewer);
  viewer.set_3d_pane_size = function (w, h) {
    if (h === undefined) { h = viewer.dom_element.offsetHeight || window.innerHeight; }
    resize(w, h);
    var c = viewer.camera;
    if (c && c.type == "OrthographicCamera") {
      var half = (c.right - c.left) / 2;
      c.left = -half; c.right = half; c.updateProjectionMatrix(); viewer.set_dirty();
    }
  };
})();
"""
#: CSS hiding meshcat's control panel (screenshots).
HIDE_CONTROLS = "<style>.dg {display: none !important;}</style>"


def html_page(command_blobs: Sequence[bytes], overlay: str = "") -> str:
    """A self-contained meshcat page that replays msgpack-encoded meshcat commands.

    The layout is that of meshcat's ``static_html()``; the commands are replayed in order
    (each is a ``data:`` URL, so the page needs no network).

    Args:
        command_blobs: The msgpack-encoded commands, in order.
        overlay: HTML added at the end of the body (e.g. a legend).
    """
    js_path = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    js = js_path.read_text(encoding="utf-8")
    commands = "\n".join(
        'fetch("data:application/octet-binary;base64,{}")'
        ".then(res => res.arrayBuffer())"
        ".then(buffer => viewer.handle_command_bytearray(new Uint8Array(buffer)));".format(
            base64.b64encode(b).decode("ascii")
        )
        for b in command_blobs
    )
    return (
        "<!DOCTYPE html>\n<html>\n<head><meta charset=utf-8><title>pinuam · MeshCat</title>"
        '</head>\n<body>\n<div id="meshcat-pane"></div>\n<script>\n'
        + js
        + "\n</script>\n<script>\n"
        'var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));\n'
        + _CENTRE_ORTHOGRAPHIC
        + commands
        + "\n</script>\n<style>body {margin: 0;} #meshcat-pane {width: 100vw; height: 100vh;"
        " overflow: hidden;}</style>\n"
        + overlay
        + '\n<script id="embedded-json"></script>\n</body>\n</html>\n'
    )


def offline_visualizer() -> meshcat.Visualizer:
    """A ``meshcat.Visualizer`` that records the scene (no server) for ``static_html()``."""
    return meshcat.Visualizer(window=OfflineWindow())


def write_html(html: str, path: str | os.PathLike) -> Path:
    """Write a page atomically and return its path.

    Raises:
        FileNotFoundError: the output folder does not exist.
    """
    from ...fileio import atomic_output

    path = Path(path)
    with atomic_output(path, suffix=".tmp.html") as tmp:
        tmp.write_text(html, encoding="utf-8")
    return path


def iframe_html(html: str, height: int = 450) -> str:
    """An ``<iframe srcdoc=...>`` embedding a page (for Jupyter's ``IPython.display.HTML``).

    Args:
        html: The page.
        height: Height of the frame [px] (resizable).
    """
    escaped = html.replace("&", "&amp;").replace('"', "&quot;")
    return (
        f'<div style="height: {int(height)}px; width: 100%; resize: both; overflow: hidden">'
        f'<iframe srcdoc="{escaped}" style="width: 100%; height: 100%; border: none">'
        "</iframe></div>"
    )
