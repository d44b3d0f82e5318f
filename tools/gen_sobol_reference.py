#!/usr/bin/python3
"""Reference data for the Sobol generator in src/pf/qmc/.

Writes the first 1024 points of SciPy's unscrambled Sobol sequence in 14 dimensions
(scipy.stats.qmc.Sobol(d=14, scramble=False), Joe & Kuo new-joe-kuo-6.21201 direction
numbers, Gray-code order) to tests/pf/data/sobol_d14_n1024.csv, and the first 256 points in
32 dimensions (every dimension of the C++ table) to tests/pf/data/sobol_d32_n256.csv. Every
value is a multiple of 2^-10, written exactly. --out/--dim/--count write one custom file.

With --directions N it instead prints the C++ table of the first N dimensions' primitive
polynomials and initial direction numbers (as SciPy ships them) used by
src/pf/qmc/sobol_directions.cc.

Run with /usr/bin/python3 (Debian's python3-scipy):
  /usr/bin/python3 tools/gen_sobol_reference.py
"""
import argparse
import os
import sys

import numpy as np
from scipy.stats import qmc


def write_reference(path, dim, count):
    points = qmc.Sobol(d=dim, scramble=False).random(count)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write("# scipy.stats.qmc.Sobol(d=%d, scramble=False).random(%d), scipy %s\n"
                % (dim, count, __import__("scipy").__version__))
        for row in points:
            f.write(",".join(repr(float(v)) for v in row) + "\n")
    print("wrote", path, points.shape)


def print_directions(count):
    import scipy.stats
    data = np.load(os.path.join(os.path.dirname(scipy.stats.__file__),
                                "_sobol_direction_numbers.npz"))
    poly, vinit = data["poly"], data["vinit"]
    for d in range(count):
        s = int(poly[d]).bit_length() - 1
        m = [int(v) for v in vinit[d][:max(s, 1)]]
        print("    {%d, {%s}}," % (int(poly[d]), ", ".join(str(v) for v in m)))


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    parser.add_argument("--out", help="write one custom file instead of the two defaults")
    parser.add_argument("--dim", type=int, default=14)
    parser.add_argument("--count", type=int, default=1024)
    parser.add_argument("--directions", type=int, default=0,
                        help="print the C++ direction-number table for this many dimensions")
    args = parser.parse_args()
    if args.directions:
        print_directions(args.directions)
    elif args.out:
        write_reference(args.out, args.dim, args.count)
    else:
        data = os.path.join(root, "tests/pf/data")
        write_reference(os.path.join(data, "sobol_d14_n1024.csv"), 14, 1024)
        write_reference(os.path.join(data, "sobol_d32_n256.csv"), 32, 256)
    return 0


if __name__ == "__main__":
    sys.exit(main())
