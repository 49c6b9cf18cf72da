"""Scenes by name or path: the shell that reads a user's scene file for ``vision.scene``.

``vision/`` is pure (it reads no user file), so reading ``--scene FILE`` happens here, once, for
every command and for certification; the text goes to :func:`vision.scene.parse_scene`.
"""
from __future__ import annotations

import difflib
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
    except FileNotFoundError:
        if path.suffix or len(path.parts) > 1:        # meant as a file
            raise SceneError("", f"scene file not found (a built-in scene is one of {', '.join(BUILTIN_SCENES)})",
                             text_source) from None
        # a bare word is a mistyped built-in name more often than a file without a suffix
        close = difflib.get_close_matches(text_source, BUILTIN_SCENES, n=1)
        hint = f"; did you mean {close[0]}?" if close else ""
        raise SceneError("", f"not a built-in scene ({', '.join(BUILTIN_SCENES)}) and no such file{hint}",
                         text_source) from None
    except OSError as exc:
        raise SceneError("", f"cannot read scene file: {exc.strerror or exc}", text_source) from None
    fmt = "json" if path.suffix.lower() == ".json" else "yaml"
    return parse_scene(text, text_source, fmt=fmt, default_name=path.stem)
