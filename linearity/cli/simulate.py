"""``linearity simulate``: PD / PID / computed-torque step response (report ch. 3, Fig. 3.4)."""
from __future__ import annotations

import argparse
import functools
import sys

import numpy as np

from .._util.errors import UserError
from .._util.inputs import per_joint
from ._common import add_deprecated_alias, add_model_args, emit, robot_from_args, table

#: the options of ``simulate`` and ``sweep``: (flag, argparse keywords)
_CONTROL_OPTIONS: list[tuple[str, dict]] = [
    ("--step", {"metavar": "S1,S2,…",
                "help": "step targets from home (q = 0): DEGREES for revolute joints (unlike --q, --q0 and "
                        "--region, which are radians; kept for compatibility), metres for prismatic ones "
                        "(default: 0 on every joint)"}),
    ("--move-time", {"type": float, "metavar": "T",
                     "help": "instead of a step, a rest-to-rest quintic motion to the --step targets "
                             "(or the --cartesian point) lasting T s"}),
    ("--cartesian", {"metavar": "X,Y,Z",
                     "help": "move the tool point on a straight line from its home position to X,Y,Z "
                             "(base frame, m) in --move-time s, through inverse kinematics"}),
    ("--tool-frame", {"metavar": "FRAME",
                      "help": "frame of the tool point (default: tool/tcp/ee if present, else the last link)"}),
    ("--tool-offset", {"metavar": "X,Y,Z", "default": "0,0,0",
                       "help": "tool point in --tool-frame, m (default 0,0,0)"}),
    ("--kp", {"metavar": "K1,K2,…",
              "help": "position gains, one per joint: N·m/rad (N/m); 1/s² for computed-torque and "
                      "linear-model; V/rad with --drive voltage (required unless --voltage)"}),
    ("--kv", {"metavar": "K1,K2,…",
              "help": "rate gains, one per joint: N·m·s/rad (N·s/m); 1/s for computed-torque and linear-model"}),
    ("--ki", {"metavar": "K1,K2,…", "help": "integral gains (pid only), N·m/(rad·s)"}),
    ("--controller", {"default": "pd", "choices": ("pd", "pid", "computed-torque", "linear-model"),
                      "help": "tau = Kp e + Kv e' (pd, default), + Ki ∫e (pid), inverse dynamics plus PD "
                              "(computed-torque), or the same with the constant mean H and G over the "
                              "joint limits (linear-model)"}),
    ("--model-error", {"metavar": "F", "type": float,
                       "help": "computed-torque only: the controller's model has every link's inertial "
                               "parameters multiplied by 1+F (e.g. 0.2)"}),
    ("--duration", {"type": float, "default": 5.0, "metavar": "T",
                    "help": "run length, s (default 5; was --time)"}),
    ("--dt", {"type": float, "default": 0.1, "metavar": "DT",
              "help": "output interval of the CSV/plots, s (default 0.1, like OUT.DYN)"}),
    ("--method", {"default": "LSODA", "help": "solve_ivp method: LSODA (default), RK45, RK23, DOP853, Radau, BDF"}),
    ("--rtol", {"type": float, "default": 1e-6, "help": "relative tolerance (default 1e-6)"}),
    ("--atol", {"type": float, "default": 1e-8, "help": "absolute tolerance (default 1e-8)"}),
    ("--stop-at-limits", {"action": "store_true",
                          "help": "stop the run when a joint leaves its limits (default: record and report)"}),
    ("--drive", {"default": "torque", "choices": ("torque", "voltage"),
                 "help": "torque (default): the controller's output is the joint torque; voltage: it "
                         "is the DC-motor voltage, tau = G kt (V - ke G q')/R (motor constants from --actuators)"}),
    ("--voltage", {"metavar": "V1,V2,…",
                   "help": "open loop: constant motor voltages, V (implies --drive voltage; no gains): the "
                           "report's constant-voltage experiment"}),
    ("--saturate", {"action": "store_true", "help": "clip joint torques at the URDF effort limits"}),
    ("--max-evaluations", {"type": int, "default": 300_000, "metavar": "N",
                           "help": "budget of right-hand-side evaluations (default 3e5); the run stops with "
                                   "the cause"}),
    ("--force", {"action": "store_true",
                 "help": "run past the documented caps (output samples, step size; docs/simulate.md)"}),
]


def add_control_args(p: argparse.ArgumentParser) -> None:
    """Options shared by ``simulate`` and ``sweep``: reference, gains, controller, solver."""
    for flag, kw in _CONTROL_OPTIONS:
        p.add_argument(flag, **kw)
    add_deprecated_alias(p, "--time", "--duration")


def parse_steps(args: argparse.Namespace, robot) -> np.ndarray:
    """``--step`` (deg / m) → targets in rad / m."""
    from ..model.robot import parse_list
    if not args.step:
        return np.zeros(robot.n)
    from .._util.numbers import split_angle_unit
    s = parse_list(args.step, "--step", robot.n)
    # plain numbers are degrees (compatibility); 30deg / 0.5rad are already radians
    suffixed = np.array([split_angle_unit(p.strip())[1] is not None for p in str(args.step).split(",")])
    return np.where(robot.is_revolute & ~suffixed, np.radians(s), s)


def make_reference(args: argparse.Namespace, robot, q0: np.ndarray | None = None):
    """The reference from ``--step``/``--move-time``/``--cartesian``: a step (default), a
    quintic joint motion, or a Cartesian straight line through IK; motions start at ``q0``
    (default home)."""
    from ..model.robot import parse_list
    from ..simulation.references import JointStep, QuinticJoint, cartesian_point_to_point, tool_frame, tool_position
    mt = getattr(args, "move_time", None)
    cart = getattr(args, "cartesian", None)
    if mt is not None and not (mt > 0):
        raise UserError(f"--move-time must be > 0 s, got {mt}")
    if cart:
        if args.step:
            raise UserError("give either --step or --cartesian, not both")
        if mt is None:
            raise UserError("--cartesian needs --move-time (duration of the straight-line motion, s)")
        target = parse_list(cart, "--cartesian", 3)
        offset = parse_list(args.tool_offset, "--tool-offset", 3)
        fid = tool_frame(robot, args.tool_frame)
        q_home = np.zeros(robot.n) if q0 is None else q0
        start = tool_position(robot, q_home, fid, offset)
        return cartesian_point_to_point(robot, start, target, mt, q_start=q_home,
                                        frame=args.tool_frame, offset=offset)
    steps = parse_steps(args, robot)
    if mt is not None:
        return QuinticJoint(np.zeros(robot.n) if q0 is None else q0, steps, mt)
    return JointStep(steps)


def controller_factory(args: argparse.Namespace, n: int):
    """Validate the gains now (errors name the option) and return ``robot ↦ Controller``."""
    from ..simulation.controllers import ConstantInput, check_gains, make_controller
    if getattr(args, "voltage", None) is not None:
        if args.kp is not None or args.kv is not None or args.ki is not None:
            raise UserError("--voltage is open loop: give it without --kp/--kv/--ki")
        if args.drive != "voltage":
            args.drive = "voltage"
        u = _voltages(args.voltage, n)
        return lambda robot: ConstantInput(u, robot.n)
    for opt in ("kp", "kv"):
        if getattr(args, opt) is None:
            raise UserError(f"--{opt} is required (gains, one per joint), unless --voltage is given")
    kp = check_gains(args.kp, n, "--kp")
    kv = check_gains(args.kv, n, "--kv")
    ki = check_gains(args.ki, n, "--ki") if args.ki is not None else None
    if args.controller == "pid" and ki is None:
        raise UserError("--controller pid needs --ki (integral gains, N·m/(rad·s))")
    # a partial, not a lambda: sweep --jobs sends the factory to worker processes
    return functools.partial(make_controller, args.controller, kp=kp, kv=kv, ki=ki,
                             model_error=args.model_error)


def _voltages(text: str, n: int) -> np.ndarray:
    from ..model.robot import parse_list
    return per_joint(parse_list(text, "--voltage"), n, "--voltage")


def sim_kwargs(args: argparse.Namespace) -> dict:
    mev = getattr(args, "max_evaluations", 300_000)
    if mev is not None and mev < 1:
        raise UserError(f"--max-evaluations must be a positive integer, got {mev}")
    return dict(t_final=args.duration, dt=args.dt, method=args.method, rtol=args.rtol, atol=args.atol,
                stop_at_limits=args.stop_at_limits, drive=getattr(args, "drive", "torque"),
                saturate=getattr(args, "saturate", False), max_evaluations=mev,
                force=getattr(args, "force", False))


def add_parser(sub) -> None:
    p = sub.add_parser("simulate", help="simulate a PD/PID/computed-torque step response; PI, "
                                        "final errors, settling times, joint-limit violations")
    add_model_args(p, payload=True)
    add_control_args(p)
    p.add_argument("--q0", metavar="Q1,Q2,…",
                   help="initial configuration, rad (m for prismatic joints), at rest; numbers take "
                        "a unit suffix (30deg, 0.5rad) (default: home, q = 0; a home outside the "
                        "joint limits is a warning naming the nearest valid pose)")
    p.add_argument("--csv", metavar="FILE", help="write t, q, dq, ddq, q_des, e, e_dot, tau every --dt "
                                                   "(the joint-data CSV dialect, docs/data.md)")
    p.add_argument("--plot", metavar="FILE", help="write positions/rates/accelerations vs time (png/pdf/svg)")
    p.set_defaults(func=run)


def summary_table(res, robot, steps, conv) -> list[str]:
    """The per-joint table and its legend (docs/cli.md): with a target, motion, final q and
    error, ISE and settling ("not settled" when the joint ends outside its band); open loop
    under constant voltages, final q and rate, peak current and stall instead."""
    names, m = robot.joint_names, res.motor
    if res.controller.get("controller") == "constant" and m is not None:
        rows = [[k + 1, names[k], conv(res.q[-1, k], k), conv(m["final_rate"][k], k), m["peak_current"][k],
                 "stalled" if m["stalled"][k] else "-"] for k in range(robot.n)]
        return [table(["joint", "name", "final q", "final rate /s", "peak current A", "stall"], rows),
                "(angles in degrees, rates in deg/s, prismatic in m and m/s; peak current: largest "
                "|(V − ke·G·q̇)/R|, signed; stalled: not turning at the end)"]
    rows = []
    for k in range(robot.n):
        st = res.settling_time[k]
        row = [k + 1, names[k], conv(steps[k], k), conv(res.q[-1, k], k), conv(res.final_error[k], k),
               float(res.ise[k]), "not settled" if st is None else f"{st:.3f}"]
        if m is not None:
            row += [m["peak_current"][k], "stalled" if m["stalled"][k] else "-"]
        rows.append(row)
    head = ["joint", "name", "motion", "final q", "final error", "ISE", "settling s"]
    return [table(head + (["peak current A", "stall"] if m is not None else []), rows),
            "(angles in degrees, prismatic in m; ISE in rad²·s; settling: the last entry into the 2 % band "
            "about the target; 'not settled': outside it at the end, or after 90 % of the run)"]


def run(args: argparse.Namespace) -> int:
    from .._util.outputs import outputs
    with outputs("simulate") as files:  # all files or none; --csv and --plot must differ
        return _run(args, files.file(args.csv, "--csv", stdout=True), files.file(args.plot, "--plot"))


def _run(args: argparse.Namespace, csv_path, plot_path) -> int:
    from ..simulation import simulate
    from ..simulation.output import write_csv
    robot = robot_from_args(args)
    make = controller_factory(args, robot.n)
    q0 = None
    if getattr(args, "q0", None):
        from .._util.numbers import parse_list
        q0 = parse_list(args.q0, "--q0", robot.n)
    ref = make_reference(args, robot, q0)
    steps = ref.step_size()
    res = simulate(robot, make(robot), ref, q0=q0, **sim_kwargs(args))
    if csv_path:
        write_csv(res, csv_path)
    if plot_path:
        from ..present.simulation_plots import plot_response
        plot_response(res, plot_path, limits=(robot.lower, robot.upper))
    data = res.to_dict()
    data["csv"], data["plot"] = args.csv, args.plot

    def text() -> str:
        rev = robot.is_revolute
        def conv(x: float, k: int) -> float:
            return float(np.degrees(x)) if rev[k] else float(x)

        out = [f"{robot.name}: {res.controller['controller']} control, {res.t_final:g} s, "
               f"{res.solver['method']} (rtol {args.rtol:g}, atol {args.atol:g}, {res.solver['nfev']} evaluations)"]
        out += summary_table(res, robot, steps, conv)
        out.append(f"PI = {res.PI:.6g}")
        sv = res.solver
        if sv.get("friction", "none") != "none" or sv.get("drive") != "torque" or sv.get("saturate"):
            out.append(f"drive: {sv['drive']}{', saturated at the effort limits' if sv['saturate'] else ''}; "
                       f"friction: {sv['friction']} ({sv['mode_changes']} stick/slip mode changes)"
                       + (("; stuck at the end: joints " + ", ".join(map(str, sv["stuck_at_end"])))
                          if sv["stuck_at_end"] else ""))
        if res.limit_violations:
            out.append("joint-limit violations:")
            for v in res.limit_violations:
                k = v["joint"] - 1
                out.append(f"  joint {v['joint']} ({v['name']}) past its {v['side']} limit "
                           f"{conv(v['limit'], k):.4g} from t = {v['time']:.3f} s"
                           + (f" to {v['exit_time']:.3f} s" if v["exit_time"] is not None else " to the end")
                           + f", worst {conv(v['value'], k):.4g}")
        else:
            out.append("no joint-limit violations")
        if args.csv:
            out.append(f"wrote {args.csv}")
        if args.plot:
            out.append(f"wrote {args.plot}")
        return "\n".join(out)

    emit(args, data, text)
    if res.stopped:
        print(f"linearity: stopped: {res.stopped}", file=sys.stderr)
        return 1
    return 0
