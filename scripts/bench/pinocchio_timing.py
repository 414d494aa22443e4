#!/usr/bin/env python3
"""Time pinocchio on the benchmark humanoid, for comparison with `cargo bench --bench dynamics`.

    python pinocchio_timing.py [--urdf PATH] [--repeat N] [--min-time S]

Loads the URDF with a free-flyer root (as scripts/golden/pinocchio_golden.py does), builds the
same deterministic state as sdk/core/benches/dynamics.rs -- mapped from signbot's canonical joint
order (depth-first from the root link, child joints in URDF document order) to pinocchio's by
joint name -- and times, each with timeit (best of --repeat runs):

    forward_kinematics       pin.forwardKinematics(model, data, q)
    frame_jacobian           pin.computeFrameJacobian(model, data, q, frame, LOCAL_WORLD_ALIGNED)
                             (takes q and runs the kinematics itself, like signbot's
                             kinematics::link_jacobian; frame = the last link in canonical order)
    rnea                     pin.rnea(model, data, q, v, a)
    crba                     pin.crba(model, data, q)              (default Convention.LOCAL)
    aba                      pin.aba(model, data, q, v, tau)       (default Convention.LOCAL;
                             tau = rnea(q, v, a), as in the Rust bench)
    center_of_mass_jacobian  pin.jacobianCenterOfMass(model, data, q)

What is subtracted (overhead_ns = call_ns + result_ns):
  call_ns    the same binding called in the same way on an *empty* pinocchio model (universe
             only, nq = nv = 0, zero-length numpy arrays, frame 0): the Python call and timeit
             loop, boost.python dispatch, eigenpy argument conversion and the creation of the
             (empty) numpy result, with an algorithm that loops over nothing.
  result_ns  materialising the real-size result as a new numpy array (the bindings return a
             copy of data.M / data.tau / ...; a C++ caller reads it in place): the time of
             numpy.copy of an array of the result's shape minus numpy.copy of an empty one.
             0 for forwardKinematics, which returns None.
net_ns = raw_ns - overhead_ns estimates the C++ time per call.

Prints JSON {name: {raw_ns, overhead_ns, net_ns, call_ns, result_ns}} on stdout; details on
stderr. Requires pinocchio (PyPI `pin` 4.1.0) and numpy.
"""

import argparse
import importlib.util
import json
import math
import os
import sys
import timeit
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
DEFAULT_URDF = os.path.join(REPO, "sdk", "core", "tests", "fixtures", "urdf", "humanoid55_floating.urdf")


def load_golden_module():
    """Reuse the golden generator's URDF loading and order mapping (its `Reduced` class)."""
    path = os.path.join(REPO, "scripts", "golden", "pinocchio_golden.py")
    spec = importlib.util.spec_from_file_location("pinocchio_golden", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def canonical_order(path):
    """signbot's canonical order: links and joints depth-first from the root link, child joints
    in document order (sdk/core/src/model/urdf.rs). A floating joint from a world link is dropped.
    Returns (links, dof_joint_names)."""
    root_el = ET.parse(path).getroot()
    links = [l.get("name") for l in root_el.findall("link")]
    joints = root_el.findall("joint")
    parent_joint, child_joints = {}, {l: [] for l in links}
    for j in joints:
        parent_joint[j.find("child").get("link")] = j
        child_joints[j.find("parent").get("link")].append(j)
    roots = [l for l in links if l not in parent_joint]
    assert len(roots) == 1, "URDF must have one root link"
    root = roots[0]
    if len(child_joints[root]) == 1 and child_joints[root][0].get("type") == "floating":
        root = child_joints[root][0].find("child").get("link")
    link_order, dofs, stack = [], [], [root]
    while stack:
        l = stack.pop()
        link_order.append(l)
        if l != root:
            j = parent_joint[l]
            if j.get("type") in ("revolute", "continuous", "prismatic") and j.find("mimic") is None:
                dofs.append(j.get("name"))
        for cj in reversed(child_joints[l]):
            stack.append(cj.find("child").get("link"))
    return link_order, dofs


def signbot_state(n_dof):
    """The state of sdk/core/benches/dynamics.rs, in signbot's order (floating base)."""
    quat = [0.1, 0.2, 0.3, 0.9]
    n = math.sqrt(sum(x * x for x in quat))
    q = [0.1, -0.2, 1.0] + [x / n for x in quat] + [0.3 * math.sin(i * 0.7) for i in range(n_dof)]
    nv = 6 + n_dof
    v = [0.5 * math.cos(i * 1.3) for i in range(nv)]
    a = [0.4 * math.sin(i * 0.9) for i in range(nv)]
    return q, v, a


def best_ns(stmt, env, repeat, min_time):
    """Best per-call time [ns] of `stmt` over `repeat` runs of a loop lasting >= min_time s."""
    t = timeit.Timer(stmt, globals=env)
    number = 1
    while True:
        if t.timeit(number) >= min_time / 4:
            break
        number *= 2
    number = max(1, int(number * 4))
    return min(t.repeat(repeat=repeat, number=number)) / number * 1e9


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--urdf", default=DEFAULT_URDF, help="floating-base URDF (default: the 55-DoF humanoid)")
    ap.add_argument("--repeat", type=int, default=7, help="timeit repeats; the best is kept (default 7)")
    ap.add_argument("--min-time", type=float, default=0.2, help="seconds per repeat (default 0.2)")
    args = ap.parse_args(argv)

    golden = load_golden_module()
    red = golden.Reduced(args.urdf, True)
    if red.has_mimic:
        raise SystemExit("mimic joints: pinocchio's model has more DoF than signbot's; not comparable")
    m, d = red.model, red.data
    links, dofs = canonical_order(args.urdf)
    assert sorted(dofs) == sorted(red.joint_names), "joint sets differ"

    # signbot order -> pinocchio order, by joint name
    q_s, v_s, a_s = signbot_state(len(dofs))
    q_red = np.array(q_s[:7] + [0.0] * len(dofs))
    v = np.zeros(m.nv)
    a = np.zeros(m.nv)
    v[:6], a[:6] = v_s[:6], a_s[:6]
    for k, name in enumerate(dofs):
        r = red.red_index[name]           # index in pinocchio's (reduced) joint order
        q_red[7 + r] = q_s[7 + k]
        v[6 + r], a[6 + r] = v_s[6 + k], a_s[6 + k]
    q = red.q_full(q_red)                 # continuous joints -> (cos, sin)
    tau = np.array(pin.rnea(m, d, q, v, a), copy=True)
    frame = m.getFrameId(links[-1], pin.FrameType.BODY)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    # the empty model: same bindings, nothing to compute
    m0 = pin.Model()
    d0 = m0.createData()
    z = np.zeros(0)
    env = dict(pin=pin, np=np, m=m, d=d, q=q, v=v, a=a, tau=tau, frame=frame, lwa=lwa,
               m0=m0, d0=d0, z=z)

    calls = {
        "forward_kinematics": ("pin.forwardKinematics(m, d, q)", "pin.forwardKinematics(m0, d0, z)"),
        "frame_jacobian": ("pin.computeFrameJacobian(m, d, q, frame, lwa)",
                           "pin.computeFrameJacobian(m0, d0, z, 0, lwa)"),
        "rnea": ("pin.rnea(m, d, q, v, a)", "pin.rnea(m0, d0, z, z, z)"),
        "crba": ("pin.crba(m, d, q)", "pin.crba(m0, d0, z)"),
        "aba": ("pin.aba(m, d, q, v, tau)", "pin.aba(m0, d0, z, z, z)"),
        "center_of_mass_jacobian": ("pin.jacobianCenterOfMass(m, d, q)", "pin.jacobianCenterOfMass(m0, d0, z)"),
    }
    print("pinocchio %s, %s: nq=%d nv=%d, frame %s (id %d); best of %d x >=%.2fs"
          % (pin.__version__, os.path.relpath(args.urdf, REPO), m.nq, m.nv, links[-1], frame,
             args.repeat, args.min_time), file=sys.stderr)
    out = {}
    for name, (stmt, empty_stmt) in calls.items():
        result = eval(stmt, env)
        raw = best_ns(stmt, env, args.repeat, args.min_time)
        call = best_ns(empty_stmt, env, args.repeat, args.min_time)
        result_ns = 0.0
        if result is not None:
            env["r_full"] = np.array(result, copy=True)
            env["r_empty"] = np.array(eval(empty_stmt, env), copy=True)
            result_ns = max(0.0, best_ns("np.copy(r_full)", env, args.repeat, args.min_time)
                            - best_ns("np.copy(r_empty)", env, args.repeat, args.min_time))
        overhead = call + result_ns
        out[name] = {"raw_ns": round(raw, 1), "overhead_ns": round(overhead, 1),
                     "net_ns": round(raw - overhead, 1), "call_ns": round(call, 1),
                     "result_ns": round(result_ns, 1)}
        print("  %-24s raw %9.1f ns  - call %7.1f - result %6.1f = net %9.1f ns"
              % (name, raw, call, result_ns, raw - overhead), file=sys.stderr)
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
