"""Scenes by name or path: the shell that reads a user's scene file for ``vision.scene``.

``vision/`` is pure (it reads no user file), so reading ``--scene FILE`` happens here, once, for
every command and for certification; the text goes to :func:`vision.scene.parse_scene`.
"""
from __future__ import annotations

import difflib
from pathlib import Path
from typing import Literal

from .vision.scene import BUILTIN_SCENES, Scene, SceneError, builtin_scene, parse_scene


def load_scene(source: str | Path) -> Scene:
    """A built-in name (``demo``, ``certification``) or a path to a ``.yaml``/``.yml``/``.json`` file."""
    text_source = str(source)
    if text_source in BUILTIN_SCENES:
        return builtin_scene(text_source)
    from arcsmm.input_files import kind_of, read_input   # the one opener: regular files only, bounded

    path = Path(source)
    try:
        if kind_of(path) == "missing":
            raise FileNotFoundError(path)
        text = read_input(path, "scene", ("spec", "other"), "a scene (YAML or JSON)").decode("utf-8")
    except FileNotFoundError:
        if path.suffix or len(path.parts) > 1:        # meant as a file
            raise SceneError("", f"scene file not found (a built-in scene is one of {', '.join(BUILTIN_SCENES)})",
                             text_source) from None
        # a bare word is a mistyped built-in name more often than a file without a suffix
        close = difflib.get_close_matches(text_source, BUILTIN_SCENES, n=1)
        hint = f"; did you mean {close[0]}?" if close else ""
        raise SceneError("", f"not a built-in scene ({', '.join(BUILTIN_SCENES)}) and no such file{hint}",
                         text_source) from None
    except UnicodeDecodeError as exc:
        raise SceneError("", f"not UTF-8 text (byte {exc.start})", text_source) from None
    except OSError as exc:
        raise SceneError("", f"cannot read scene file: {exc.strerror or exc}", text_source) from None
    fmt: Literal["yaml", "json"] = "json" if path.suffix.lower() == ".json" else "yaml"
    return parse_scene(text, text_source, fmt=fmt, default_name=path.stem)
