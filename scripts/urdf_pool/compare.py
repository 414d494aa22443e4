#!/usr/bin/env python3
"""Loads every URDF under a folder with pinocchio and with `signbot model`, and compares them.

The pool of issue 20: real robot descriptions (e.g. Gepetto's example-robot-data, the robots
pinocchio's own tests use). For each file: does pinocchio load it, does signbot, and for both the
DoF count and total mass (fixed base). Prints a Markdown table and a summary line.

    target/pyenv/bin/python scripts/urdf_pool/compare.py POOL_DIR [--signbot target/debug/signbot]
"""
import argparse
import json
import pathlib
import subprocess
import sys


def pinocchio_load(path):
    import pinocchio as pin

    # With mimic joints coupled, as signbot couples them; pinocchio refuses some mimic tags that
    # way (a mimic on a fixed joint), and loads the file without coupling then.
    mimic = True
    try:
        model = pin.buildModelFromUrdf(str(path), mimic=True)
    except Exception:
        mimic = False
        try:
            model = pin.buildModelFromUrdf(str(path))
        except Exception as e:  # pinocchio raises ValueError/RuntimeError/std::exception wrappers
            return None, str(e).splitlines()[0][:80] if str(e) else type(e).__name__
    mass = sum(model.inertias[i].mass for i in range(1, model.njoints))
    return {"nv": model.nv, "mass": mass, "mimic": mimic}, None


def signbot_load(exe, path):
    out = subprocess.run([exe, "model", str(path), "--fixed-base", "--json"], capture_output=True, text=True, timeout=120)
    if out.returncode != 0:
        return None, out.stderr.strip().splitlines()[-1][:100] if out.stderr.strip() else f"exit {out.returncode}"
    report = json.loads(out.stdout)
    warnings = [l for l in out.stderr.splitlines() if l.startswith("warning:")]
    return {"nv": report["dof"], "mass": report["total_mass"], "warnings": len(warnings)}, None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("pool", type=pathlib.Path)
    ap.add_argument("--signbot", default="target/debug/signbot")
    args = ap.parse_args()
    files = sorted(args.pool.rglob("*.urdf"))
    rows, both, pin_only, sb_only, agree = [], 0, 0, 0, 0
    for f in files:
        p, perr = pinocchio_load(f)
        s, serr = signbot_load(args.signbot, f)
        rel = f.relative_to(args.pool)
        if p and s:
            both += 1
            same_mass = abs(p["mass"] - s["mass"]) <= 1e-6 * max(1.0, p["mass"])
            # Where pinocchio cannot couple the mimic joints, signbot has fewer DoFs by them.
            same = same_mass and (p["nv"] == s["nv"] or (not p["mimic"] and s["nv"] < p["nv"]))
            agree += same
            note = "" if p["mimic"] else " (pinocchio without mimic coupling)"
            rows.append(f"| {rel} | {p['nv']} / {s['nv']}{note} | {p['mass']:.4f} / {s['mass']:.4f} | {'yes' if same else 'NO'} | {s['warnings']} |")
        elif p:
            pin_only += 1
            rows.append(f"| {rel} | {p['nv']} / refused | — | signbot refuses: {serr} | |")
        elif s:
            sb_only += 1
            rows.append(f"| {rel} | refused / {s['nv']} | — | pinocchio refuses: {perr} | {s['warnings']} |")
        else:
            rows.append(f"| {rel} | both refuse | — | pinocchio: {perr}; signbot: {serr} | |")
    print("| file | DoF (pinocchio / signbot) | mass kg (pinocchio / signbot) | same | signbot warnings |")
    print("|---|---|---|---|---|")
    print("\n".join(rows))
    print(f"\n{len(files)} files: both load {both} (same mass and DoFs, mimic joints aside: {agree}), only pinocchio {pin_only}, only signbot {sb_only}")
    return 0 if pin_only == 0 and agree == both else 1


if __name__ == "__main__":
    sys.exit(main())
