"""A to-scale drawing of any robot at a pose: a top view (X–Y) and a side view (X–Z) side by
side, as an SVG document or a PNG image (matplotlib, the same geometry).

The geometry is the project's own: the design as a general description
(`model.robots.as_description`), inverse kinematics at the pose (`model.robot.kinematics`),
every body's rigid motion (`model.robot.posture.body_motions`) and the flexible members' end
points of the posture's structure (`model.robot.posture.robot_structure`); nothing is
derived per robot family.

What is drawn, in F0 (MODEL.md §1: Z points down, so the side view has the base at the top):

* the ground: the convex outline of every point where a joint or a member meets the ground;
* every rigid body: the convex outline of its joint points (pair joints' points, member ends,
  Π-joint pivot centres, its centre of mass; the platform's TCP), or a marker for one point;
* every flexible member as one line per view: one ``<path class="member" data-member="…">``
  element per member, its two subpaths the member in the top and in the side view;
* each Π-joint's or spatial parallelogram's short sides (``class="pi-bar"``), so that with its
  members every parallelogram shows its four bars; a prismatic (or cylindrical, helical)
  joint's slide (``class="slide"``);
* kinematic pairs as small circles (filled: actuated), hinged member ends as smaller ones,
  the TCP as a cross, the origin of F0 with its axes, a scale bar in mm.

Both views have one scale (``data-scale-px-per-m`` on the root element, px per m): a length L
(m) seen in its true size in a view is drawn L × scale long.  Colours and widths are
presentation attributes (no ``style`` element or attribute), and every name from a description
(robot, bodies, joints, members) enters the document as escaped text or a quoted attribute,
never as markup.
"""

from __future__ import annotations

import io
import math
import re
from dataclasses import dataclass, field
from xml.sax.saxutils import escape, quoteattr

import numpy as np

__all__ = ["robot_drawing", "robot_scene", "scene_svg", "scene_png", "robot_png", "Scene", "Shape"]

#: The largest drawing area of the two views together (px): the scale is chosen to fit it.
MAX_WIDTH_PX = 1000.0
MAX_HEIGHT_PX = 560.0
MARGIN_PX = 30.0
GAP_PX = 50.0
HEADER_PX = 56.0
FOOTER_PX = 56.0

POSE_KEYS = {"3T": ("x", "y", "z"), "3T1R": ("x", "y", "z", "phi"), "6": ("x", "y", "z", "rx", "ry", "rz")}
MEMBER_COLOURS = {"Pi": "#1f5fbf", "SPi": "#2a8c4a", "member": "#c05a00"}

_NOT_XML = re.compile("[^\t\n\r\u0020-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")


def _clean(text) -> str:
    """`text` as a string XML 1.0 can hold: characters it cannot (control characters, lone
    surrogates) become U+FFFD."""
    return _NOT_XML.sub("\ufffd", str(text))


def _text(text) -> str:
    return escape(_clean(text))


def _attr(text) -> str:
    return quoteattr(_clean(text))


@dataclass
class Shape:
    """One element of the drawing, in page pixels (x right, y down).

    kind: ``path`` (`polylines`, each a list of (x, y); closed ones as polygons), ``circles``
    (`circles`, each (x, y, r); an SVG group of circles), ``line`` (one segment, `polylines[0]`)
    or ``text`` (at `at`, `text`, `size` px, `anchor` start/middle/end).  `cls` the SVG class,
    `data` the ``data-*`` attributes, `title` a tooltip; fill/stroke colours, stroke width (px)."""

    kind: str
    cls: str
    polylines: list = field(default_factory=list)
    closed: bool = False
    circles: list = field(default_factory=list)
    at: tuple = (0.0, 0.0)
    text: str = ""
    size: float = 12.0
    anchor: str = "start"
    data: dict = field(default_factory=dict)
    title: str | None = None
    fill: str = "none"
    fill_opacity: float = 1.0
    stroke: str = "#000000"
    width: float = 1.0
    dash: str | None = None


@dataclass
class Scene:
    """A drawing: page size (px), scale (px per m), the shapes in drawing order, a title, and per
    view its page transform: {view: (x0, y0, ix, iy)} with page = (x0 + s·p[ix], y0 + s·p[iy])
    for a point p (m, F0)."""

    width: float
    height: float
    scale: float
    shapes: list[Shape]
    title: str
    views: dict


@dataclass
class _Geometry:
    """Points (m, F0, at the pose) of everything drawn."""

    name: str
    pose: np.ndarray
    motion: str
    ground: list
    bodies: dict  # name -> list of points
    platform: str
    members: list  # (name, joint name, kind, a, b, hinge_a, hinge_b)
    pi_bars: list  # (joint name, a, b)
    pairs: list  # (name, kind, point, actuated, slide (a, b) or None)
    tcp: np.ndarray


def _as_description(design):
    from model.robots import as_description, design_from_data

    if isinstance(design, dict):
        design = design_from_data(design)
    return as_description(design)


def _geometry(design, pose) -> _Geometry:
    from model.robot import compile_robot, inverse_kinematics
    from model.robot.analysis import robot_poses
    from model.robot.description import MemberJoint, PairJoint, PiJoint
    from model.robot.posture import body_motions, robot_structure
    from model.structure import GROUND

    desc = _as_description(design)
    robot = compile_robot(desc)
    if pose is not None:
        pose = np.asarray(pose, dtype=float)
        if pose.ndim != 1 or not np.all(np.isfinite(pose)):
            keys = ", ".join(POSE_KEYS[desc.platform.motion])
            raise ValueError(f"pose: expected one pose of finite numbers ({keys})")
    try:
        p = robot_poses(robot, pose)[:1, :1]  # (1, 1, k)
    except ValueError as e:
        raise ValueError(re.sub(r"^poses:", "pose:", str(e))) from None
    ik = inverse_kinematics(robot, p)
    if not bool(ik.ok[0, 0]):
        raise ValueError(str(ik.reason[0, 0]) or "pose out of reach")
    motions, _ = body_motions(robot, ik.q, p)
    structure = robot_structure(robot, ik.q, p)

    def move(body, x):
        rot, pos = motions[body]
        return rot[0, 0] @ np.asarray(x, dtype=float)[0] + pos[0, 0]

    def turn(body, v):
        return motions[body][0][0, 0] @ np.asarray(v, dtype=float)[0]

    spec = robot.spec
    points: dict[str, list] = {GROUND: []}
    for b in spec.bodies:
        points[b.name] = []
        com = robot.bodies[b.name]["com"]
        if com is not None:
            points[b.name].append(move(b.name, com))
    pairs, pi_bars, members = [], [], []
    # the structure's members, in its order: per joint realised by members, its members
    owners = [(ji, k) for ji, j in enumerate(spec.joints) if not isinstance(j, PairJoint)
              for k in range(1 if isinstance(j, MemberJoint) else len(j.members))]
    if len(owners) != len(structure.members):
        raise ValueError("the structure's members do not match the description's joints")
    for (ji, _), m in zip(owners, structure.members):
        j = spec.joints[ji]
        a, b = np.asarray(m.end_i.point)[0, 0], np.asarray(m.end_j.point)[0, 0]
        points[m.end_i.body].append(a)
        points[m.end_j.body].append(b)
        members.append((m.name, j.name, j.kind, a, b, m.end_i.kind != "rigid", m.end_j.kind != "rigid"))
    for ji, j in enumerate(spec.joints):
        ja = robot.joints[ji]
        if isinstance(j, PairJoint):
            here = move(j.child, ja.data["point"])
            there = move(j.parent, ja.data["point"])
            points[j.parent].append(there)
            points[j.child].append(here)
            slide = None
            if j.kind in ("P", "C", "H"):
                e = turn(j.parent, ja.data["axis"])
                lo, hi = 0.0, float(np.dot(here - there, e))
                if j.range is not None:
                    from model.robot.expressions import evaluate

                    k = 1 if j.kind == "C" else 0
                    if len(j.range) > k:
                        lo = min(lo, float(evaluate(j.range[k][0], desc.parameters)))
                        hi = max(hi, float(evaluate(j.range[k][1], desc.parameters)))
                slide = (there + lo * e, there + hi * e)
            actuated = j.actuation is not None
            pairs.append((j.name, j.kind, here, actuated, slide))
        elif not isinstance(j, MemberJoint):
            points[j.parent].append(move(j.parent, ja.data["c1"]))
            points[j.child].append(move(j.child, ja.data["c2"]))
            ends = [(mm[3], mm[4]) for mm, (jj, _) in zip(members, owners) if jj == ji]
            offs = ja.data["offset"][0]
            layers: dict[float, list[int]] = {}
            for k in range(len(j.members)):
                key = round(float(ja.data["offset_n"][0, k]), 9) if isinstance(j, PiJoint) else 0.0
                layers.setdefault(key, []).append(k)
            for ks in layers.values():
                if len(ks) < 2:
                    continue
                lo, hi = min(ks, key=lambda k: offs[k]), max(ks, key=lambda k: offs[k])
                pi_bars.append((j.name, ends[lo][0], ends[hi][0]))
                pi_bars.append((j.name, ends[lo][1], ends[hi][1]))
    platform = spec.platform.body
    tcp = move(platform, robot.tcp)
    points[platform].append(tcp)
    ground = points.pop(GROUND)
    return _Geometry(desc.name, p[0, 0], spec.platform.motion, ground, points, platform, members, pi_bars, pairs,
                     tcp)


def _hull(pts: np.ndarray) -> np.ndarray:
    """The convex hull (counter-clockwise, Andrew's monotone chain) of 2-D points (n, 2)."""
    pts = np.unique(np.round(pts, 9), axis=0)
    if len(pts) <= 2:
        return pts

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 1e-15:
            lower.pop()
        lower.append(p)
    for p in pts[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 1e-15:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def _nice_length(limit_m: float) -> float:
    """The longest 1, 2 or 5 × 10ⁿ mm not over `limit_m` (m), in m."""
    limit_mm = max(limit_m * 1000.0, 1e-6)
    exp = math.floor(math.log10(limit_mm))
    best = 10.0 ** exp
    for f in (1, 2, 5):
        if f * 10.0 ** exp <= limit_mm:
            best = f * 10.0 ** exp
    return best / 1000.0


def _fmt_pose(g: _Geometry) -> str:
    parts = []
    for key, v in zip(POSE_KEYS[g.motion], g.pose):
        if key in ("x", "y", "z"):
            parts.append(f"{key} = {v * 1000:.1f} mm")
        elif key == "phi":
            parts.append(f"φ = {math.degrees(v):.2f}°")
        else:
            parts.append(f"{key} = {v:.4f} rad")
    return ", ".join(parts)


def robot_scene(design, pose=None) -> Scene:
    """The drawing of a robot at a pose, as shapes in page pixels (see the module doc).

    `design`: an SMG or Delta design, a general description, or interchange data (dict);
    `pose`: the platform's pose in its motion type's coordinates (m, rad: x, y, z for 3T;
    x, y, z, φ for 3T1R, a 3T robot also taking x, y, z, 0; x, y, z, rx, ry, rz for 6), by
    default the design's reference pose.  ValueError, with the reason, for a pose out of
    reach or of the wrong size."""
    g = _geometry(design, pose)
    every = [g.tcp, np.zeros(3)] + list(g.ground) + [p for ps in g.bodies.values() for p in ps]
    every += [x for m in g.members for x in m[3:5]]
    every += [x for *_, s in g.pairs if s is not None for x in s]
    pts = np.array(every)
    axes = {"top": (0, 1), "side": (0, 2)}
    lo, hi = {}, {}
    for view, (ix, iy) in axes.items():
        lo[view] = pts[:, [ix, iy]].min(0)
        hi[view] = pts[:, [ix, iy]].max(0)
    extent = max(float(np.max(hi[v] - lo[v])) for v in axes)
    pad = 0.08 * extent + 0.02
    for v in axes:
        lo[v], hi[v] = lo[v] - pad, hi[v] + pad
    size = {v: hi[v] - lo[v] for v in axes}
    scale = min((MAX_WIDTH_PX - GAP_PX) / (size["top"][0] + size["side"][0]),
                MAX_HEIGHT_PX / max(size["top"][1], size["side"][1]))
    width = 2 * MARGIN_PX + GAP_PX + scale * (size["top"][0] + size["side"][0])
    height = HEADER_PX + scale * max(size["top"][1], size["side"][1]) + FOOTER_PX
    x0 = {"top": MARGIN_PX, "side": MARGIN_PX + scale * size["top"][0] + GAP_PX}
    views = {v: (x0[v] - scale * lo[v][0], HEADER_PX - scale * lo[v][1], *axes[v]) for v in axes}

    def px(view, p):
        ox, oy, ix, iy = views[view]
        return (ox + scale * p[ix], oy + scale * p[iy])

    def both(segment):  # one polyline per view
        return [[px(v, p) for p in segment] for v in axes]

    shapes: list[Shape] = []
    title = f"{g.name}: {_fmt_pose(g)}"
    shapes.append(Shape("text", "title", at=(MARGIN_PX, 22.0), text=title, size=15.0))
    labels = {"top": "top view (X–Y, from above)", "side": "side view (X–Z, Z down)"}
    for v in axes:
        x, y = x0[v], HEADER_PX
        w, h = scale * size[v][0], scale * size[v][1]
        shapes.append(Shape("path", "view-frame", [[(x, y), (x + w, y), (x + w, y + h), (x, y + h)]], closed=True,
                            data={"view": v}, stroke="#b0b0b0", width=1.0))
        shapes.append(Shape("text", "view-label", at=(x, y - 8.0), text=labels[v], size=12.0, data={"view": v}))
    # the origin of F0 and its axes in each view (X right; top view: Y down the page; side view: Z down)
    for v in axes:
        o = px(v, np.zeros(3))
        arrow = 28.0
        for name, d in (("X", (arrow, 0.0)), ("Y" if v == "top" else "Z", (0.0, arrow))):
            shapes.append(Shape("line", "frame-axis", [[o, (o[0] + d[0], o[1] + d[1])]], data={"view": v},
                                stroke="#808080", width=1.0))
            shapes.append(Shape("text", "frame-label", at=(o[0] + d[0] + (3 if d[0] else -3), o[1] + d[1] +
                                                            (4 if d[0] else 12)), text=name, size=10.0,
                                data={"view": v}))
    # the ground
    if g.ground:
        gp = np.array(g.ground)
        outline = []
        for v, (ix, iy) in axes.items():
            outline.append([px(v, _lift(q, ix, iy)) for q in _hull(gp[:, [ix, iy]])])
        shapes.append(Shape("path", "ground", outline, closed=True, title="ground", fill="#9a9a9a",
                            fill_opacity=0.2, stroke="#555555", width=3.0))
    # the rigid bodies
    for name, ps in g.bodies.items():
        if not ps:
            continue
        bp = np.array(ps)
        is_platform = name == g.platform
        outline = []
        for v, (ix, iy) in axes.items():
            hull = _hull(bp[:, [ix, iy]])
            if len(hull) == 1:
                cx, cy = px(v, _lift(hull[0], ix, iy))
                r = 5.0
                outline.append([(cx - r, cy), (cx, cy - r), (cx + r, cy), (cx, cy + r)])
            else:
                outline.append([px(v, _lift(q, ix, iy)) for q in hull])
        shapes.append(Shape("path", "body platform" if is_platform else "body", outline, closed=True,
                            data={"body": name}, title=name, fill="#e8a33d" if is_platform else "#c9d3e0",
                            fill_opacity=0.6, stroke="#8a5a10" if is_platform else "#5a6b80", width=3.0))
    # slides of prismatic, cylindrical and helical joints
    for name, kind, _, _, slide in g.pairs:
        if slide is not None:
            shapes.append(Shape("path", "slide", both(slide), data={"joint": name}, title=f"{name} ({kind})",
                                stroke="#6b6b6b", width=5.0, dash="6 3"))
    # the flexible members: one element each, a line in each view
    for name, joint, kind, a, b, *_ in g.members:
        shapes.append(Shape("path", "member", both((a, b)), data={"member": name, "joint": joint},
                            title=f"{name} ({joint})", stroke=MEMBER_COLOURS.get(kind, "#000000"), width=2.5))
    # the parallelograms' short sides
    for joint, a, b in g.pi_bars:
        shapes.append(Shape("path", "pi-bar", both((a, b)), data={"joint": joint}, title=joint, stroke="#303030",
                            width=2.0))
    # hinged member ends and kinematic pairs
    hinges = [p for m in g.members for p, hinged in ((m[3], m[5]), (m[4], m[6])) if hinged]
    if hinges:
        shapes.append(Shape("circles", "hinge", circles=[(*px(v, p), 2.2) for p in hinges for v in axes],
                            fill="#ffffff", stroke="#303030", width=1.0))
    for name, kind, point, actuated, _ in g.pairs:
        shapes.append(Shape("circles", "joint actuated" if actuated else "joint",
                            circles=[(*px(v, point), 4.5) for v in axes], data={"joint": name, "kind": kind},
                            title=f"{name} ({kind}{', actuated' if actuated else ''})",
                            fill="#202020" if actuated else "#ffffff", stroke="#202020", width=1.5))
    # the TCP
    cross = []
    for v in axes:
        cx, cy = px(v, g.tcp)
        cross += [[(cx - 8, cy), (cx + 8, cy)], [(cx, cy - 8), (cx, cy + 8)]]
    shapes.append(Shape("path", "tcp", cross, title="TCP", stroke="#d01010", width=2.0))
    for v in axes:
        cx, cy = px(v, g.tcp)
        shapes.append(Shape("text", "tcp-label", at=(cx + 10, cy - 6), text="TCP", size=11.0, data={"view": v},
                            fill="#d01010"))
    # the scale bar
    bar = _nice_length(0.3 * float(size["top"][0]))
    y = height - FOOTER_PX / 2
    x1, x2 = MARGIN_PX, MARGIN_PX + scale * bar
    shapes.append(Shape("line", "scale-bar", [[(x1, y), (x2, y)]], data={"length-mm": f"{bar * 1000:g}"},
                        width=2.0))
    for x in (x1, x2):
        shapes.append(Shape("line", "scale-bar-tick", [[(x, y - 5), (x, y + 5)]], width=2.0))
    shapes.append(Shape("text", "scale-bar-label", at=(x2 + 8, y + 4), text=f"{bar * 1000:g} mm", size=12.0))
    return Scene(width, height, scale, shapes, title, views)


def _lift(q2, ix, iy) -> np.ndarray:
    """A 2-D view point back as a 3-D point (the third coordinate 0) for the page transform."""
    p = np.zeros(3)
    p[ix], p[iy] = q2
    return p


def _n(x: float) -> str:
    return f"{x:.2f}"


def _path_d(shape: Shape) -> str:
    parts = []
    for line in shape.polylines:
        if not line:
            continue
        parts.append("M " + " L ".join(f"{_n(x)} {_n(y)}" for x, y in line) + (" Z" if shape.closed else ""))
    return " ".join(parts)


def _paint(shape: Shape, text: bool = False) -> str:
    if text:
        return f' fill="{shape.fill if shape.fill != "none" else "#000000"}"'
    out = f' fill="{shape.fill}" stroke="{shape.stroke}" stroke-width="{shape.width:g}"'
    if shape.fill != "none" and shape.fill_opacity != 1.0:
        out += f' fill-opacity="{shape.fill_opacity:g}"'
    if shape.dash:
        out += f' stroke-dasharray="{shape.dash}"'
    return out + ' stroke-linecap="round" stroke-linejoin="round"'


def scene_svg(scene: Scene) -> str:
    """The scene as a standalone SVG 1.1 document (a string)."""
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<svg xmlns="http://www.w3.org/2000/svg" version="1.1" width="{_n(scene.width)}" '
           f'height="{_n(scene.height)}" viewBox="0 0 {_n(scene.width)} {_n(scene.height)}" role="img" '
           f'aria-label={_attr(scene.title)} data-scale-px-per-m="{scene.scale:.6f}">',
           f"<title>{_text(scene.title)}</title>",
           f'<rect x="0" y="0" width="{_n(scene.width)}" height="{_n(scene.height)}" fill="#ffffff"/>']
    for s in scene.shapes:
        attrs = f' class="{s.cls}"' + "".join(f" data-{k}={_attr(v)}" for k, v in s.data.items())
        tip = f"<title>{_text(s.title)}</title>" if s.title else ""
        if s.kind == "text":
            anchor = "" if s.anchor == "start" else f' text-anchor="{s.anchor}"'
            out.append(f'<text{attrs} x="{_n(s.at[0])}" y="{_n(s.at[1])}" font-family="sans-serif" '
                       f'font-size="{s.size:g}"{anchor}{_paint(s, text=True)}>{_text(s.text)}</text>')
        elif s.kind == "line":
            (xa, ya), (xb, yb) = s.polylines[0][:2]
            out.append(f'<line{attrs} x1="{_n(xa)}" y1="{_n(ya)}" x2="{_n(xb)}" y2="{_n(yb)}"{_paint(s)}/>')
        elif s.kind == "circles":
            circles = "".join(f'<circle cx="{_n(x)}" cy="{_n(y)}" r="{r:g}"/>' for x, y, r in s.circles)
            out.append(f"<g{attrs}{_paint(s)}>{tip}{circles}</g>")
        else:
            out.append(f'<path{attrs} d="{_path_d(s)}"{_paint(s)}>{tip}</path>' if tip
                       else f'<path{attrs} d="{_path_d(s)}"{_paint(s)}/>')
    out.append("</svg>")
    return "\n".join(out) + "\n"


def scene_png(scene: Scene, dpi: float = 100.0) -> bytes:
    """The scene rendered with matplotlib as PNG bytes (one pixel per page pixel at 100 dpi; a
    figure of its own, without pyplot, so no backend is changed)."""
    from matplotlib.colors import to_rgba
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, Polygon

    fig = Figure(figsize=(scene.width / 100.0, scene.height / 100.0), dpi=dpi)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(0, scene.width)
    ax.set_ylim(scene.height, 0)
    ax.set_aspect("equal")
    ax.axis("off")
    pt = 72.0 / 100.0  # points per page pixel
    for z, s in enumerate(scene.shapes):
        if s.kind == "text":
            ax.text(s.at[0], s.at[1], _clean(s.text), fontsize=s.size * pt, ha={"start": "left", "middle": "center",
                    "end": "right"}[s.anchor], va="baseline", color=s.fill if s.fill != "none" else "#000000",
                    parse_math=False, zorder=z)
        elif s.kind == "circles":
            for x, y, r in s.circles:
                ax.add_patch(Circle((x, y), r, facecolor=s.fill, edgecolor=s.stroke, linewidth=s.width * pt,
                                    zorder=z))
        else:
            dashes = (0, [float(v) * 1.0 for v in s.dash.split()]) if s.dash else "solid"
            for line in s.polylines:
                if s.closed and len(line) >= 2:
                    face = "none" if s.fill == "none" else to_rgba(s.fill, s.fill_opacity)
                    ax.add_patch(Polygon(line, closed=True, facecolor=face, edgecolor=s.stroke,
                                         linewidth=s.width * pt, joinstyle="round", zorder=z))
                else:
                    xs, ys = zip(*line)
                    ax.plot(xs, ys, color=s.stroke, linewidth=s.width * pt, linestyle=dashes,
                            solid_capstyle="round", zorder=z)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, facecolor="#ffffff")
    return buf.getvalue()


def robot_drawing(design_or_description, pose=None) -> str:
    """An SVG document (a string) of the robot at `pose` (default: its reference pose): a top
    view (X–Y) and a side view (X–Z, the base at the top) to one scale; see `robot_scene` for
    the arguments and the module doc for what is drawn.  ValueError for a pose out of reach."""
    return scene_svg(robot_scene(design_or_description, pose))


def robot_png(design_or_description, pose=None) -> bytes:
    """The same drawing as `robot_drawing`, as PNG bytes (matplotlib)."""
    return scene_png(robot_scene(design_or_description, pose))
