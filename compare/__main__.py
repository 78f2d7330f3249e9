"""Command-line entry point: ``python -m compare <study> --help``."""

import argparse
import sys


def build_parser():
    p = argparse.ArgumentParser(prog="python -m compare", description=__doc__)
    sub = p.add_subparsers(dest="study", required=True)

    b = sub.add_parser("bench-norms", help="time our H∞/H2 norms against SLICOT and python-control")
    b.add_argument("--out", default="results/bench-norms", help="output folder (JSON, PNG, PDF)")
    b.add_argument("--orders", type=int, nargs="+", default=[10, 20, 50, 100, 200])
    b.add_argument("--repeats", type=int, default=7, help="runs per timing (median)")
    b.add_argument("--seed", type=int, default=0)
    return p


def main(argv=None):
    args = build_parser().parse_args(argv)
    if args.study == "bench-norms":
        from . import bench_norms
        bench_norms.main(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
