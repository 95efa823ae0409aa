"""``linearity export MODEL|DESIGN_DIR -o FILE [--repair-inertia] [--no-meshes]``: write the
robot (or a design's optimised robot, springs included) as a MuJoCo MJCF file that runs — a
motor per joint, the URDF's visual and collision meshes in ``<stem>_meshes/`` beside it,
contacts between non-adjacent links, armature and damping from ``--actuators`` — checked
against the toolkit's H and G in MuJoCo before it is written (docs/view_export.md)."""
from __future__ import annotations

from ._common import add_deprecated_alias, emit, table
from ._target import add_target_args, load_target


def add_parser(sub) -> None:
    p = sub.add_parser("export", help="write a robot or a design folder as MuJoCo MJCF (springs as "
                                      "spatial tendons); needs the mujoco extra")
    add_target_args(p)
    p.add_argument("-o", "--output", metavar="FILE.xml", default=None,
                   help="MJCF file to write (.xml or .mjcf; was --mjcf)")
    add_deprecated_alias(p, "--mjcf", "--output")
    p.add_argument("--repair-inertia", action="store_true",
                   help="replace physically inconsistent links by the nearest consistent ones with "
                        "the same H, C, G (MuJoCo refuses inconsistent inertias)")
    p.add_argument("--no-meshes", action="store_true",
                   help="leave the URDF's visual and collision geometry out (capsules for a picture, no "
                        "collisions)")
    p.set_defaults(func=run)


def run(args) -> int:
    from pathlib import Path

    from .._util.errors import UserError
    from ..present.export.mjcf import require_mujoco, write_mjcf

    if args.output is None:
        raise UserError("export needs -o/--output FILE.xml: the MJCF file to write")
    if Path(args.output).suffix.lower() not in (".xml", ".mjcf"):
        raise UserError(f"--output {args.output}: the file name must end in .xml or .mjcf")
    require_mujoco()
    robot, folder = load_target(args, repair_inertia=args.repair_inertia)
    bad = {nm: pr for nm, pr in robot.consistency.items()} if not args.repair_inertia else {}
    if bad:
        nm, pr = next(iter(bad.items()))
        raise UserError(f"link '{nm}' of {robot.name} is physically inconsistent ({pr[0]}); MuJoCo "
                        "refuses it: add --repair-inertia to replace it by an equivalent consistent link")
    info = write_mjcf(robot, args.output, meshes=not args.no_meshes)
    repairs = [r.to_dict() for r in getattr(robot, "repairs", [])]
    data = {"model": robot.name, "mjcf": info["path"], "joints": robot.joint_names,
            "springs": [s.to_dict() for s in robot.springs], "gravity": robot.gravity.tolist(),
            "check": info.get("check"), "repairs": repairs, "meshes": info["meshes"],
            "actuators": robot.actuators is not None,
            "design_folder": str(folder.path) if folder else None}

    def text() -> str:
        lines = [f"wrote {info['path']}: {robot.name}, {robot.n} joints with motors, {len(robot.springs)} springs, "
                 f"{len(info['meshes'])} mesh files"]
        ck = info.get("check")
        if ck:
            lines.append(f"MuJoCo agrees with the toolkit at random q: max |ΔH| {ck['H']:.2g}, "
                         f"max |ΔG| {ck['G']:.2g} (gravity + springs)")
        for r in getattr(robot, "repairs", []):
            lines.append(f"repaired {r.text()} (H, C, G unchanged)")
            lines.append(table(["parameter", "before", "after"],
                               [[k, b, a] for k, (b, a) in r.changes.items()]))
        return "\n".join(lines)
    return emit(args, data, text)
