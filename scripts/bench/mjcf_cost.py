#!/usr/bin/env python3
"""Per-step cost of MuJoCo models, side by side in one run (issue 22, goal 4).

    mjcf_cost.py [--steps N] [--reps R] [--variants] LABEL=MODEL.xml [LABEL=MODEL.xml ...]

Each model is stepped the way the signbot backend steps it (scripts/bench/mujoco_native.c does
the same in C): `mj_step`, then `mj_kinematics` and `mj_comPos`; it starts from its first
keyframe (the generated MJCF's `initial`, a published model's `stand`/`home`) with `ctrl` = the
keyframe's controls (its position servos hold that pose), and is reset to the keyframe every
simulated second (a floating robot held by constant targets topples after about a second, so
each second is the same drop onto the feet and settle). The forcerange clamp is switched off,
as MujocoWorld does for its implicit PD (position servos with `forcerange` set only).

Reported per model, the median of R repetitions of N steps (the repetitions of all models are
interleaved, so a load change on the shared machine hits each model alike):
  us_per_step      wall-clock microseconds per step (the loop alone)
  us_per_sim_s     the same per simulated second (steps/s depend on dt)
  stages           MuJoCo's own timers per step (mjData.timer: position = kinematics, inertia,
                   collision, constraint making; velocity; actuation; constraint = the solver;
                   advance = the integrator)
  ncon, nefc       mean contacts and constraint rows per step
  niter            mean solver iterations per step

--variants LABEL (repeatable) also times that model with one setting changed at a time
(integrator, solver iterations and tolerance, jacobian, cone, contacts or joint limits off), to
show what each costs. A variant that diverges shows it in the `warn` column (MuJoCo's warning
count; warnings are not printed).

--native EXE also runs each model (not the variants) through the plain-C loop of
scripts/bench/mujoco_native.c (compiled; the same calls without Python), interleaved with the
Python repetitions, and reports its microseconds per step as `C us/step`.

Needs the `mujoco` wheel (3.17.0 in target/pyenv) and numpy.
"""

import argparse
import copy
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import mujoco
import numpy as np


def load(path):
    m = mujoco.MjModel.from_xml_path(path)
    # Position servos with a forcerange: the backend clips by the end-of-step torque itself.
    if m.nu and (m.actuator_gaintype == mujoco.mjtGain.mjGAIN_FIXED).all():
        m.actuator_forcelimited[:] = 0
    return m


def start(m, d):
    if m.nkey:
        mujoco.mj_resetDataKeyframe(m, d, 0)
    else:
        mujoco.mj_resetData(m, d)
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)


def run(m, steps):
    """One repetition: (seconds, per-step sums of timers, ncon, nefc, niter)."""
    d = mujoco.MjData(m)
    reset_every = max(1, round(1.0 / m.opt.timestep))
    start(m, d)
    ctrl = d.ctrl.copy()
    ncon = nefc = niter = 0
    t0 = time.perf_counter()
    for i in range(steps):
        if i and i % reset_every == 0:
            start(m, d)
            d.ctrl[:] = ctrl
        mujoco.mj_step(m, d)
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        ncon += d.ncon
        nefc += d.nefc
        niter += int(d.solver_niter[0])
    elapsed = time.perf_counter() - t0
    warnings = int(sum(w.number for w in d.warning))
    timers = {
        name: d.timer[getattr(mujoco.mjtTimer, "mjTIMER_" + name.upper())].duration / steps
        for name in (
            "step",
            "position",
            "pos_kinematics",
            "pos_inertia",
            "pos_collision",
            "pos_make",
            "velocity",
            "actuation",
            "constraint",
            "advance",
        )
    }
    return elapsed, timers, ncon / steps, nefc / steps, niter / steps, warnings


def native(exe, path, m, steps, workdir):
    """Microseconds per step of the C loop on `path` (controls: the first keyframe's)."""
    ctrl = os.path.join(workdir, "ctrl.txt")
    values = m.key_ctrl[0] if m.nkey else [0.0] * m.nu
    with open(ctrl, "w") as f:
        f.write("\n".join(repr(float(v)) for v in values) + "\n")
    reset_every = max(1, round(1.0 / m.opt.timestep))
    out = subprocess.run(
        [exe, path, ctrl, str(steps), str(reset_every), "1"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    rate = next(float(line.split()[3]) for line in out.splitlines() if line.startswith("rep "))
    return 1e6 / rate


def python_overhead(steps):
    """The Python loop with MuJoCo calls on an empty model: subtracted from every model."""
    m = mujoco.MjModel.from_xml_string("<mujoco/>")
    elapsed, *_ = run(m, steps)
    return elapsed / steps


def variants():
    """(label, function changing a copy of the model) of the settings that cost time."""

    def opt(**kw):
        def f(mm):
            for k, v in kw.items():
                setattr(mm.opt, k, v)

        return f

    def no_contacts(mm):
        mm.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT

    def no_limits(mm):
        mm.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_LIMIT

    return [
        ("integrator discrete", opt(integrator=mujoco.mjtIntegrator.mjINT_DISCRETE)),
        ("integrator implicitfast", opt(integrator=mujoco.mjtIntegrator.mjINT_IMPLICITFAST)),
        ("integrator euler", opt(integrator=mujoco.mjtIntegrator.mjINT_EULER)),
        ("iterations 10", opt(iterations=10)),
        ("tolerance 1e-6", opt(tolerance=1e-6)),
        ("ls_iterations 10", opt(ls_iterations=10)),
        ("jacobian dense", opt(jacobian=mujoco.mjtJacobian.mjJAC_DENSE)),
        ("jacobian sparse", opt(jacobian=mujoco.mjtJacobian.mjJAC_SPARSE)),
        ("cone elliptic", opt(cone=mujoco.mjtCone.mjCONE_ELLIPTIC)),
        ("solver CG", opt(solver=mujoco.mjtSolver.mjSOL_CG)),
        ("no contacts", no_contacts),
        ("no joint limits", no_limits),
    ]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("models", nargs="+", help="LABEL=MODEL.xml")
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--reps", type=int, default=5)
    p.add_argument("--variants", action="append", default=[], metavar="LABEL")
    p.add_argument("--json", help="write the results here too")
    p.add_argument("--native", metavar="EXE", help="the compiled scripts/bench/mujoco_native.c")
    a = p.parse_args()
    # Diverging variants are expected; their warnings are counted (mjData.warning), not printed.
    mujoco.set_mju_user_warning(lambda message: None)
    cases = []
    paths = {}
    for spec in a.models:
        label, _, path = spec.partition("=")
        m = load(path)
        cases.append((label, m))
        paths[label] = path
        print(
            f"{label}: nq {m.nq} nv {m.nv} nu {m.nu} ngeom {m.ngeom} nbody {m.nbody} "
            f"dt {m.opt.timestep} integrator {mujoco.mjtIntegrator(m.opt.integrator).name} "
            f"solver {mujoco.mjtSolver(m.opt.solver).name} iterations {m.opt.iterations} "
            f"tolerance {m.opt.tolerance} jacobian {mujoco.mjtJacobian(m.opt.jacobian).name} "
            f"cone {mujoco.mjtCone(m.opt.cone).name}",
            file=sys.stderr,
        )
    extra = []
    for base_label, base in cases:
        if base_label not in a.variants:
            continue
        for name, change in variants():
            mm = copy.copy(base)
            change(mm)
            extra.append((f"{base_label} [{name}]", mm))
    cases += extra
    results = {label: [] for label, _ in cases}
    overhead = []
    natives = {label: [] for label in paths}
    workdir = tempfile.mkdtemp()
    for _ in range(a.reps):
        overhead.append(python_overhead(a.steps))
        for label, m in cases:
            results[label].append(run(m, a.steps))
            if a.native and label in paths:
                natives[label].append(native(a.native, paths[label], m, a.steps, workdir))
    loop = statistics.median(overhead)
    out = {"python_loop_us": loop * 1e6, "steps": a.steps, "reps": a.reps, "models": {}}
    ref = None
    print(f"python loop overhead {loop * 1e6:.2f} us/step (subtracted)")
    print(
        f"{'model':44s} {'us/step':>8s} {'us/sim s':>9s} {'ratio':>6s} {'C us/step':>9s} "
        f"{'C ratio':>7s} {'ncon':>5s} {'nefc':>6s} "
        f"{'niter':>5s} {'pos':>6s} {'coll':>6s} {'make':>6s} {'vel':>6s} {'act':>6s} "
        f"{'solve':>6s} {'adv':>6s} warn"
    )
    for label, m in cases:
        rs = results[label]
        k = sorted(range(len(rs)), key=lambda i: rs[i][0])[len(rs) // 2]
        elapsed, timers, ncon, nefc, niter, warnings = rs[k]
        us = (elapsed / a.steps - loop) * 1e6
        c_us = statistics.median(natives[label]) if natives.get(label) else None
        if ref is None:
            ref, c_ref = us, c_us
        t = {name: v * 1e6 for name, v in timers.items()}
        out["models"][label] = {
            "us_per_step": us,
            "us_per_sim_s": us / m.opt.timestep,
            "dt": m.opt.timestep,
            "ncon": ncon,
            "nefc": nefc,
            "niter": niter,
            "timers_us": t,
            "warnings": warnings,
            "all_us_per_step": [(r[0] / a.steps - loop) * 1e6 for r in rs],
            "c_us_per_step": c_us,
            "all_c_us_per_step": natives.get(label),
        }
        c_text = f"{c_us:9.1f} {c_us / c_ref:7.2f}" if c_us and c_ref else f"{'-':>9s} {'-':>7s}"
        print(
            f"{label:44s} {us:8.1f} {us / m.opt.timestep / 1e3:8.1f}k {us / ref:6.2f} {c_text} "
            f"{ncon:5.1f} "
            f"{nefc:6.1f} {niter:5.2f} {t['position']:6.1f} {t['pos_collision']:6.1f} "
            f"{t['pos_make']:6.1f} {t['velocity']:6.1f} {t['actuation']:6.1f} "
            f"{t['constraint']:6.1f} {t['advance']:6.1f} {warnings}"
        )
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
