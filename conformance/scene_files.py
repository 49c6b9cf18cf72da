"""Scenes by name or path: the shell that reads a user's scene file for ``vision.scene``.

``vision/`` is pure (it reads no user file), so reading ``--scene FILE`` happens here, once, for
every command and for certification; the text goes to :func:`vision.scene.parse_scene`.
"""
from __future__ import annotations

from pathlib import Path

from .vision.scene import BUILTIN_SCENES, Scene, SceneError, builtin_scene, parse_scene


def load_scene(source: str | Path) -> Scene:
    """A built-in name (``demo``, ``certification``) or a path to a ``.yaml``/``.yml``/``.json`` file."""
    text_source = str(source)
    if text_source in BUILTIN_SCENES:
        return builtin_scene(text_source)
    path = Path(source)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise SceneError("", f"cannot read scene file: {exc.strerror or exc}", text_source) from None
    fmt = "json" if path.suffix.lower() == ".json" else "yaml"
    return parse_scene(text, text_source, fmt=fmt, default_name=path.stem)
