"""``linearity view MODEL|DESIGN_DIR [--q …] [-o FILE.png|FILE.html]``: a 3D picture of a
robot or of a design (bodies, rails, springs, CoMs before/after) — a PNG rendered headless, or
a self-contained interactive HTML page (docs/view_export.md)."""
from __future__ import annotations

from ._common import add_deprecated_alias, emit
from ._target import add_target_args, load_target

OUT_TYPES = (".png", ".html", ".htm")


def add_parser(sub) -> None:
    p = sub.add_parser("view", help="3D view of a robot or a design folder: PNG (headless) or an "
                                    "interactive offline HTML page")
    add_target_args(p)
    p.add_argument("--q", metavar="Q1,Q2,…", help="joint values (rad or m; expressions in pi); "
                                                   "default mid-range (0 for full turns)")
    p.add_argument("-o", "--output", metavar="FILE.png|FILE.html", default=None,
                   help="output file (default <model>.png in the current folder; was --out)")
    add_deprecated_alias(p, "--out", "--output")
    p.add_argument("--no-meshes", action="store_true", help="capsules instead of the URDF's visual meshes")
    p.add_argument("--collision", action="store_true",
                   help="draw the links' collision geometry (convex hulls); an HTML view of a design with "
                        "geometry limits has it, hidden, behind a checkbox")
    p.add_argument("--elev", type=float, default=22.0, help="PNG camera elevation (deg)")
    p.add_argument("--azim", type=float, default=-60.0, help="PNG camera azimuth (deg)")
    p.set_defaults(func=run)


def run(args) -> int:
    from pathlib import Path

    from .._util.errors import UserError
    from ..model.robot import parse_list
    from ..present.view import build_scene, write_html, write_png

    out = Path(args.output) if args.output else None
    if out is not None and out.suffix.lower() not in OUT_TYPES:
        raise UserError(f"--output {out}: unknown output type '{out.suffix or '(none)'}'; use .png or .html")
    robot, folder = load_target(args)
    q = parse_list(args.q, "--q") if args.q else None
    if out is None:
        out = Path(f"{robot.name}.png")
    collision = True if args.collision else (None if out.suffix.lower() != ".png" else False)
    scene = build_scene(robot, folder, q=q, meshes=not args.no_meshes, collision=collision)
    if out.suffix.lower() == ".png":
        write_png(scene, out, elev=args.elev, azim=args.azim)
    else:
        write_html(scene, out)
    data = {"model": robot.name, "out": str(out), "q": scene.q.tolist(), "links": scene.mesh_source,
            "triangles": int(sum(len(m.F) for m in scene.meshes)),
            "bodies": sum(1 for m in scene.meshes if m.group == "body"),
            "springs": len(robot.springs), "notes": scene.notes,
            "collision_hulls": sum(1 for m in scene.meshes if m.group == "collision")}
    return emit(args, data, lambda: f"wrote {out} ({robot.name}; links from {scene.mesh_source}, "
                f"{data['triangles']} triangles, {data['bodies']} bolt-on bodies, {data['springs']} springs)"
                + "".join(f"\nnote: {n}" for n in scene.notes))
