"""`smg draw DESIGN [--pose x,y,z[,phi]] --out FILE.svg|FILE.png`: a to-scale drawing of any robot
(an SMG, a Delta, a general description) at a pose, a top and a side view (`app.drawing`)."""

from __future__ import annotations

from pathlib import Path

__all__ = ["draw", "FORMATS"]

#: the output formats, by the file's suffix
FORMATS = (".svg", ".png")


def draw(design, pose, out: str) -> int:
    """Draw `design` (any family's design or a general description) at `pose` (the platform's
    pose in its motion type's coordinates, m and rad; None: its reference pose) into the file
    `out` (SVG or PNG, by its suffix) and say so on standard output.  ValueError, one line, for
    another suffix, a pose out of reach or a file that cannot be written."""
    from .drawing import robot_scene, scene_png, scene_svg

    suffix = Path(out).suffix.lower()
    if suffix not in FORMATS:
        raise ValueError(f"--out: {out}: the drawing's file must end in .svg or .png")
    scene = robot_scene(design, pose)
    data = scene_svg(scene).encode("utf-8") if suffix == ".svg" else scene_png(scene)
    try:
        Path(out).write_bytes(data)
    except OSError as e:
        raise ValueError(f"--out: {out}: cannot write ({e.strerror or e})") from None
    print(f"wrote {out} (top and side views, {scene.scale / 1000:.4g} px per mm)")
    return 0
