#!/usr/bin/env python3
"""Compares two tvp-replay output directories (e.g. the x86-64 and the aarch64 build on the
same recording): fixes.csv, nmea.txt and mavlink.bin.

    tools/compare-replays.py REFERENCE_DIR OTHER_DIR [--tolerant]

Default: every file must be byte-identical (exit 1 otherwise). With --tolerant, differences
are accepted when fixes.csv has the same rows, the same discrete columns (valid, target,
mode, status, height_source) and every numeric column within the tolerances below; the
FC streams are then compared sentence by sentence / frame by frame and only counted, since
their fields are fixes.csv's values rounded for the wire. Prints one line per file.
"""
import csv
import io
import sys

# Largest difference accepted per fixes.csv column with --tolerant (units as the column
# names say). Rounding differences between two IEEE-754 builds are ~1e-12 relative; the
# bars are far below anything the FC could notice and far above such rounding.
TOLERANCE = {
    "north_m": 1e-4, "east_m": 1e-4, "down_m": 1e-4, "alt_m": 1e-4, "height_m": 1e-4,
    "lat_deg": 1e-9, "lon_deg": 1e-9,
    "yaw_deg": 1e-4, "sigma_yaw_deg": 1e-4,
    "sigma_h_m": 1e-4, "sigma_v_m": 1e-4,
    "score": 1e-3,
}
DISCRETE = ("t_ns", "valid", "target", "mode", "status", "height_source")


def read(path):
    with open(path, "rb") as f:
        return f.read()


def compare_fixes(a, b):
    ra = list(csv.DictReader(io.StringIO(a.decode())))
    rb = list(csv.DictReader(io.StringIO(b.decode())))
    problems = []
    if len(ra) != len(rb):
        return ["row count %d vs %d" % (len(ra), len(rb))], {}
    worst = {}
    for i, (x, y) in enumerate(zip(ra, rb)):
        for col in x:
            if x[col] == y.get(col):
                continue
            if col in DISCRETE or col not in TOLERANCE:
                problems.append("row %d column %s: %r vs %r" % (i + 1, col, x[col], y.get(col)))
                continue
            d = abs(float(x[col]) - float(y[col]))
            worst[col] = max(worst.get(col, 0.0), d)
            if d > TOLERANCE[col]:
                problems.append("row %d %s differs by %g (> %g)" % (i + 1, col, d, TOLERANCE[col]))
    return problems, worst


def main(argv):
    tolerant = "--tolerant" in argv
    dirs = [a for a in argv[1:] if not a.startswith("--")]
    if len(dirs) != 2:
        sys.exit(__doc__)
    ok = True
    for name in ("fixes.csv", "nmea.txt", "mavlink.bin"):
        a, b = (read("%s/%s" % (d, name)) for d in dirs)
        if a == b:
            print("  %-12s byte-identical (%d bytes)" % (name, len(a)))
            continue
        if name == "fixes.csv":
            problems, worst = compare_fixes(a, b)
            spread = ", ".join("%s %.3g" % kv for kv in sorted(worst.items()))
            print("  %-12s differs: max |diff| %s" % (name, spread or "-"))
            for p in problems[:10]:
                print("    " + p)
            ok = ok and tolerant and not problems
        else:
            units_a = a.split(b"\n") if name == "nmea.txt" else [a[i:i + 1] for i in range(len(a))]
            units_b = b.split(b"\n") if name == "nmea.txt" else [b[i:i + 1] for i in range(len(b))]
            what = "sentences" if name == "nmea.txt" else "bytes"
            n = sum(x != y for x, y in zip(units_a, units_b)) + abs(len(units_a) - len(units_b))
            print("  %-12s differs: %d of %d %s" % (name, n, max(len(units_a), len(units_b)), what))
            ok = ok and tolerant and len(a) == len(b)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
