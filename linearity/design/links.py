"""A design file's link references resolved on the robot: a 1-based joint number or a link or
joint name → the link, and a spring's ``(from, to)`` links checked to lie on one branch."""
from __future__ import annotations

from .._util.errors import UserError


def resolve_link(robot, ref, key: str) -> int:
    """A 1-based joint number or a link/joint name → 0-based link index."""
    if isinstance(ref, int):
        if not 1 <= ref <= robot.n:
            raise UserError(f"{key}: link {ref} does not exist; {robot.name} has links 1…{robot.n}")
        return ref - 1
    s = str(ref)
    if s.isdigit():
        return resolve_link(robot, int(s), key)
    for names in (robot.link_names, robot.joint_names):
        if s in names:
            return names.index(s)
    raise UserError(f"{key}: no link or joint named '{s}'; links are "
                    + ", ".join(f"{k + 1}={nm}" for k, nm in enumerate(robot.link_names)))


def spring_links(robot, sp) -> tuple[int, int]:
    """``(from, to)`` links of a :class:`~linearity.design.spec.SpringSpec` (1-based, 0 = ground;
    ``from`` defaults to the parent of ``to``), checked to lie on one branch."""
    from ..model.springs import SpringError, path_joints
    j = resolve_link(robot, sp.to_link, f"{sp.key}.to") + 1
    if sp.from_link is None:
        i = int(robot.model.parents[j])
    elif sp.from_link == 0 or sp.from_link == "0":
        i = 0
    else:
        i = resolve_link(robot, sp.from_link, f"{sp.key}.from") + 1
    if i >= j:
        raise UserError(f"{sp.label}: from = link {i} is not before to = link {j}; a spring runs from a "
                        "link to a later link of its branch")
    try:
        path_joints(robot, i, j)
    except SpringError as e:
        raise UserError(f"{sp.label}: {e}") from None
    return i, j
