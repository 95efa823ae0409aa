"""3D view of a robot or a design: the scene as data in joint frames (:mod:`.scene`), meshes
(:mod:`.meshes`), a headless PNG (:mod:`.png`) and a self-contained HTML page (:mod:`.html`)."""
from __future__ import annotations

from .html import page_html, viewer_block, viewer_library, write_html  # noqa: F401
from .png import render_figure, write_png  # noqa: F401
from .scene import Scene, build_scene  # noqa: F401
