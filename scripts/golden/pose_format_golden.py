#!/usr/bin/env python3
"""Golden values of pose-format's `.pose` reader, for signbot's reader to be checked against.

    python pose_format_golden.py --out DIR       # read DIR/*.pose, write DIR/pose_format_golden.json
    python pose_format_golden.py --check DIR     # regenerate and compare with the committed JSON
    python pose_format_golden.py --summary LEXICON --json OUT.json
                                                 # one summary per .pose file under LEXICON

Everything a file holds is recorded as pose-format 0.15.0 reads it (`Pose.read`, NumPy body):

* the header: version, width, height, depth, and per component its name, point format, point
  names, limbs and colours (in `headers`, each distinct header once; a file's `header` is its
  index there);
* the body: fps, frames, people, points, dims, the shapes of data and confidence;
* the float32 values as exact checksums: CRC-32 (zlib) of the little-endian float32 bytes of
  `body.data.data` (the raw coordinates, masked or not) and of `body.confidence`, with their
  byte counts; floats elsewhere (version, fps, samples) also as their float32 bit patterns, so
  that nothing depends on how a JSON reader rounds decimals;
* masked points (pose-format's mask, confidence == 0): their count, the CRC-32 of the mask as one
  byte (0/1) per point, and for --out also every masked `[frame, person, point]`;
* a few sampled points (for --out): frames first, middle and last × the first point, the first
  point of each hand component and the last point.

Only reads; nothing here depends on the platform, so --check compares exactly (same JSON values,
same set of files).
"""

import argparse
import json
import os
import sys
import zlib
from importlib import metadata

import numpy as np
from pose_format import Pose

SCRIPT_REL = "scripts/golden/pose_format_golden.py"
GOLDEN_NAME = "pose_format_golden.json"
HAND_COMPONENTS = ("LEFT_HAND_LANDMARKS", "RIGHT_HAND_LANDMARKS")


def f32_bits(x):
    return int(np.array([x], dtype="<f4").view("<u4")[0])


def crc32_f32(a):
    b = np.ascontiguousarray(np.asarray(a), dtype="<f4").tobytes()
    return zlib.crc32(b), len(b)


def describe(path, full):
    """What pose-format reads from one file (see the module docs)."""
    with open(path, "rb") as f:
        pose = Pose.read(f.read())
    h, body = pose.header, pose.body
    data = np.ma.getdata(body.data)
    conf = np.asarray(body.confidence)
    if data.dtype != np.float32 or conf.dtype != np.float32:
        raise SystemExit("%s: pose-format read %s / %s, expected float32" % (path, data.dtype, conf.dtype))
    frames, people, points, dims = data.shape
    comps = []
    for c in h.components:
        comps.append({
            "name": c.name,
            "format": c.format,
            "points": list(c.points),
            "limbs": [[int(a), int(b)] for a, b in c.limbs],
            "colors": [[int(v) for v in rgb] for rgb in np.asarray(c.colors).reshape(-1, 3)],
        })
    data_crc, data_bytes = crc32_f32(data)
    conf_crc, conf_bytes = crc32_f32(conf)
    masked = conf == 0
    # pose-format's own mask must be the confidence rule, on every coordinate.
    mask = np.ma.getmaskarray(body.data)
    if not np.array_equal(mask, np.repeat(masked[..., None], dims, axis=-1)):
        raise SystemExit("%s: pose-format's mask is not confidence == 0" % path)
    header = {
        "version": float(h.version),
        "version_f32_bits": f32_bits(h.version),
        "width": int(h.dimensions.width),
        "height": int(h.dimensions.height),
        "depth": int(h.dimensions.depth),
        "components": comps,
    }
    out = {
        "fps": float(body.fps),
        "fps_f32_bits": f32_bits(body.fps),
        "frames": int(frames),
        "people": int(people),
        "points": int(points),
        "dims": int(dims),
        "data_shape": [int(v) for v in data.shape],
        "confidence_shape": [int(v) for v in conf.shape],
        "data_crc32": data_crc,
        "data_bytes": data_bytes,
        "confidence_crc32": conf_crc,
        "confidence_bytes": conf_bytes,
        "masked_count": int(masked.sum()),
        "mask_crc32": zlib.crc32(masked.astype(np.uint8).tobytes()),
    }
    if full:
        out["masked_points"] = [[int(f), int(p), int(k)] for f, p, k in np.argwhere(masked)]
        starts, base = {}, 0
        for c in h.components:
            starts[c.name] = base
            base += len(c.points)
        picks = [0] + [starts[n] for n in HAND_COMPONENTS if n in starts] + [points - 1]
        samples = []
        for f in sorted({0, frames // 2, frames - 1}):
            for k in picks:
                for person in range(people):
                    xyz = data[f, person, k]
                    samples.append({
                        "frame": int(f),
                        "person": int(person),
                        "point": int(k),
                        "masked": bool(masked[f, person, k]),
                        "confidence": float(conf[f, person, k]),
                        "confidence_f32_bits": f32_bits(conf[f, person, k]),
                        "data": [float(v) for v in xyz],
                        "data_f32_bits": [f32_bits(v) for v in xyz],
                    })
        out["samples"] = samples
    return header, out


def describe_all(d, files, full):
    """Per file its body summary and `header`: an index into the list of distinct headers (the
    600 lexicon files share a few 14 kB headers)."""
    headers, keys, described = [], {}, {}
    for rel in files:
        header, body = describe(os.path.join(d, rel), full)
        key = json.dumps(header, sort_keys=True)
        if key not in keys:
            keys[key] = len(headers)
            headers.append(header)
        body["header"] = keys[key]
        described[rel] = body
    return headers, described


def pose_files(d, recursive):
    if recursive:
        found = []
        for dp, dns, fns in os.walk(d):
            dns.sort()
            found += [os.path.join(dp, fn) for fn in fns if fn.endswith(".pose")]
    else:
        found = [os.path.join(d, fn) for fn in os.listdir(d) if fn.endswith(".pose")]
    return sorted(os.path.relpath(p, d).replace(os.sep, "/") for p in found)


def generate(d):
    files = pose_files(d, recursive=False)
    if not files:
        raise SystemExit("no .pose file in %s" % d)
    headers, described = describe_all(d, files, full=True)
    return {
        "generator": SCRIPT_REL,
        "pose_format": metadata.version("pose-format"),
        "headers": headers,
        "files": described,
    }


def json_diffs(a, b, path="$"):
    if type(a) is not type(b):
        return ["%s: %r (regenerated) vs %r (committed)" % (path, a, b)]
    if isinstance(a, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            if k not in b:
                out.append("%s.%s: missing from the committed file" % (path, k))
            elif k not in a:
                out.append("%s.%s: not produced any more" % (path, k))
            else:
                out += json_diffs(a[k], b[k], "%s.%s" % (path, k))
        return out
    if isinstance(a, list):
        if len(a) != len(b):
            return ["%s: length %d (regenerated) vs %d (committed)" % (path, len(a), len(b))]
        out = []
        for i, (x, y) in enumerate(zip(a, b)):
            out += json_diffs(x, y, "%s[%d]" % (path, i))
        return out
    return [] if a == b else ["%s: %r (regenerated) vs %r (committed)" % (path, a, b)]


def write_json(path, value):
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(value, f, indent=1, ensure_ascii=False, sort_keys=True)
        f.write("\n")
    os.replace(tmp, path)


def check(d):
    print("regenerating %s from %s/*.pose ..." % (GOLDEN_NAME, d))
    new = generate(d)
    path = os.path.join(d, GOLDEN_NAME)
    try:
        with open(path, encoding="utf-8") as f:
            old = json.load(f)
    except (OSError, ValueError) as e:
        print("  MISMATCH  %s: %s" % (path, e))
        return 1
    diffs = json_diffs(new, old)
    for line in diffs[:10]:
        print("  MISMATCH  " + line)
    if len(diffs) > 10:
        print("  ... %d more" % (len(diffs) - 10))
    print("%d file(s) checked, %d difference(s)" % (len(new["files"]), len(diffs)))
    return 1 if diffs else 0


def summary(lexicon, out):
    files = pose_files(lexicon, recursive=True)
    if not files:
        raise SystemExit("no .pose file under %s" % lexicon)
    headers, described = describe_all(lexicon, files, full=False)
    value = {
        "generator": SCRIPT_REL,
        "pose_format": metadata.version("pose-format"),
        "lexicon": os.path.abspath(lexicon),
        "headers": headers,
        "files": described,
    }
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    write_json(out, value)
    print("%d file(s) of %s summarised into %s" % (len(files), lexicon, out))
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--out", metavar="DIR", help="read DIR/*.pose, write DIR/" + GOLDEN_NAME)
    g.add_argument("--check", metavar="DIR", help="regenerate and compare with DIR/" + GOLDEN_NAME)
    g.add_argument("--summary", metavar="LEXICON", help="summarise every .pose file under LEXICON")
    ap.add_argument("--json", metavar="OUT", help="where --summary writes (e.g. target/...json)")
    args = ap.parse_args(argv)
    if args.summary:
        if not args.json:
            ap.error("--summary needs --json OUT")
        return summary(args.summary, args.json)
    if args.json:
        ap.error("--json goes with --summary")
    if args.out:
        value = generate(args.out)
        write_json(os.path.join(args.out, GOLDEN_NAME), value)
        print("wrote %s (%d file(s), pose-format %s)" % (os.path.join(args.out, GOLDEN_NAME),
                                                          len(value["files"]), value["pose_format"]))
        return 0
    return check(args.check)


if __name__ == "__main__":
    sys.exit(main())
