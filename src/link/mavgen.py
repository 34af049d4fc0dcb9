#!/usr/bin/env python3
"""Generate the MAVLink 2 C headers from the common.xml shipped with pymavlink.

Usage: mavgen.py <output-dir>
Equivalent to `mavgen --lang=C --wire-protocol=2.0 common.xml`, but finds the XML inside
the installed pymavlink so the build does not depend on a separate mavlink checkout.
"""
import os
import sys
from argparse import Namespace

import pymavlink
from pymavlink.generator import mavgen, mavparse


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    xml = os.path.join(os.path.dirname(pymavlink.__file__), "dialects", "v20", "common.xml")
    if not os.path.exists(xml):
        print(f"mavgen.py: {xml} not found in pymavlink {pymavlink.__file__}", file=sys.stderr)
        return 1
    opts = Namespace(output=sys.argv[1], language="C", wire_protocol=mavparse.PROTOCOL_2_0,
                     validate=mavgen.DEFAULT_VALIDATE, strict_units=False,
                     error_limit=200, exit_code=True)
    return 0 if mavgen.mavgen(opts, [xml]) else 1


if __name__ == "__main__":
    sys.exit(main())
