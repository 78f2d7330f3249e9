"""Command-line entry point: ``python -m compare <study> --help``."""

import argparse
import importlib
import sys

from h2hinf import H2HinfError


def _int_at_least(low):
    def parse(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"an integer is needed; got {text!r}") from None
        if v < low:
            raise argparse.ArgumentTypeError(f"must be at least {low}; got {v}")
        return v
    parse.__name__ = f"integer >= {low}"
    return parse


def build_parser():
    p = argparse.ArgumentParser(prog="python -m compare", description=__doc__)
    sub = p.add_subparsers(dest="study", required=True)

    b = sub.add_parser("bench-norms", help="time our H∞/H2 norms against SLICOT and python-control")
    b.add_argument("--out", default="results/bench-norms", help="output folder (JSON, PNG, PDF)")
    b.add_argument("--orders", type=int, nargs="+", default=[10, 20, 50, 100, 200])
    b.add_argument("--repeats", type=int, default=7, help="runs per timing (median)")
    b.add_argument("--seed", type=int, default=0)
    b.add_argument("--threads", type=int, nargs="+", default=[1, 2],
                   help="BLAS thread counts to time at (default: 1 2)")
    b.add_argument("--quiet-only", action="store_true",
                   help="skip the runs beside a busy second process")
    c = sub.add_parser("lmi-compleib", help="LMI baseline on COMPleib: status, bound, value, time")
    c.add_argument("--out", default="results/lmi-compleib")
    c.add_argument("--max-nx", type=int, default=30)
    c.add_argument("--plants", nargs="*", default=None, help="plant names (default: all with nx <= max-nx)")
    t = sub.add_parser("lmi-tradeoff", help="Scherer Ex. 7: min H2 s.t. H∞ <= γ0")
    t.add_argument("--out", default="results/lmi-tradeoff")
    t.add_argument("--gammas", type=float, nargs="+", default=[10, 12, 15, 20, 30])
    s = sub.add_parser("lmi-scaling", help="LMI solve time against plant order, beside Riccati")
    s.add_argument("--out", default="results/lmi-scaling")
    s.add_argument("--orders", type=int, nargs="+", default=[5, 10, 20, 40, 60])
    s.add_argument("--repeats", type=int, default=1)
    s.add_argument("--seed", type=int, default=0)
    c2 = sub.add_parser("compleib", help="fixed-order (default SOF) H∞ on COMPleib with nonsmooth.tune")
    c2.add_argument("--out", default="results/compleib", help="folder for the JSON, CSV and plots")
    c2.add_argument("--order", type=int, default=0, help="controller order (0: static output feedback)")
    c2.add_argument("--max-nx", type=int, default=30, help="plants with at most this many states")
    c2.add_argument("--plants", nargs="*", default=None, help="COMPleib names (default: every plant "
                                                                 "up to --max-nx)")
    c2.add_argument("--starts", type=int, default=5, help="starts of each tune (nonsmooth.tune)")
    c2.add_argument("--seed", type=int, default=0, help="seed of the random starts")
    c2.add_argument("--jobs", type=int, default=1, help="processes for the starts of each tune (n_jobs)")
    c2.add_argument("--no-lmi", action="store_true", help="skip the LMI columns (timing of tune alone)")
    c2.add_argument("--default-call", action="store_true",
                    help="tune(prob, order=ORDER, seed=SEED) with every other option at its default "
                         "(--starts, --jobs and --ftol ignored)")
    c2.add_argument("--ftol", type=float, default=0.0,
                    help="nonsmooth.tune's relative-progress stopping test (0: off)")
    cv = sub.add_parser("conservatism", help="LMI bound vs achieved vs fixed order vs lower bounds")
    cv.add_argument("--problem", default="scherer-ex7", help="scherer-ex7, etlf (the pipeline's LMI problem: the eps = 1e-13 "
                    "synthesis model at the start's balanced Ka), etlf-true-eps or compleib:NAME")
    cv.add_argument("--out", default="results/conservatism")
    cv.add_argument("--orders", type=int, nargs="*", default=[1, 2])
    cv.add_argument("--starts", type=int, default=2)
    cv.add_argument("--maxiter", type=int, default=300)
    cv.add_argument("--seed", type=int, default=0)
    sw = sub.add_parser("sweep", help="ET-LF design-space sweep (cached, resumable, joblib/Dask)")
    sw.add_argument("--param", required=True, choices=["modulus-margin", "dac-noise", "safety",
                                                       "suspension", "order"])
    sw.add_argument("--values", nargs="+", required=True)
    sw.add_argument("--out", default="results/sweep")
    sw.add_argument("--jobs", type=_int_at_least(1), default=1, help="processes (joblib loky backend)")
    sw.add_argument("--scheduler", default=None, help="Dask scheduler address (joblib's dask backend)")
    sw.add_argument("--seed", type=_int_at_least(0), default=0)
    sw.add_argument("--maxiter", type=_int_at_least(1), default=40,
                    help="nonsmooth.tune iterations per point (default: the pipeline's, 40)")
    cg = sub.add_parser("cost-growth", help="run time against plant order: lmi.synthesize, nonsmooth.tune")
    cg.add_argument("--out", default="results/cost-growth")
    cg.add_argument("--orders", type=int, nargs="+", default=[4, 8, 16, 30, 60])
    cg.add_argument("--repeats", type=int, default=1, help="runs per plant (median)")
    cg.add_argument("--plants", type=int, default=3, help="seeded random plants per order")
    cg.add_argument("--lmi-max-n", type=int, default=40, help="largest n for lmi.synthesize")
    cg.add_argument("--tune-order", type=int, default=2, help="controller order for nonsmooth.tune")
    cg.add_argument("--maxiter", type=int, default=100)
    cg.add_argument("--seed", type=int, default=0)
    el = sub.add_parser("etlf-lmi", help="the LMI on the ET-LF problem: every route, status, bound, conditioning")
    el.add_argument("--out", default="results/etlf-lmi")
    el.add_argument("--solver", default=None, help="also try this CVXPY SDP solver on the pure H2 route "
                    "(e.g. SDPA from the separately installed, GPL, sdpa-multiprecision)")
    el.add_argument("--solver-options", default="{}", help="JSON dict of options for --solver, e.g. "
                    "'{\"lambdaStar\": 1e10, \"epsilonStar\": 1e-20, \"epsilonDash\": 1e-20}'")
    el.add_argument("--margin", type=float, default=1e-6, help="LMI strictness margin of the --solver route")
    el.add_argument("--mixed", action="store_true", help="also run the mixed problem with --solver")
    er = sub.add_parser("etlf-robust", help="ET-LF over a model set (masses ±5 %%, damping ±50 %%): "
                        "the nominal design vs one tuned for every model")
    er.add_argument("--out", default="results/etlf-robust")
    er.add_argument("--corners", action="store_true", help="add the four mass × damping corners")
    er.add_argument("--maxiter", type=int, default=60, help="iterations of the model-set tune")
    er.add_argument("--final-maxiter", type=int, default=None,
                    help="iterations of the tune on the full set (default: --maxiter)")
    er.add_argument("--seed", type=int, default=0)
    er.add_argument("--sizes", type=float, nargs="+", default=[0.05, 0.2, 0.5, 1.0],
                    help="continuation: the variations' size at each stage (1 = the full set)")
    er.add_argument("--five", action="store_true",
                    help="the five-model set: nominal, masses ±5 %% alike, damping ±50 %% "
                         "(without the alternating-mass models)")
    er.add_argument("--max-halvings", type=int, default=4,
                    help="a failed stage is retried half way from the last size reached, this often")
    er.add_argument("--order", type=int, default=None,
                    help="order of the model-set controller (default: the nominal design's; "
                         "higher pads it)")
    er.add_argument("--u-margin", type=float, default=0.95,
                    help="the nominal design's u_rms rebalanced to this fraction of 10 V before "
                         "the study (the loop unchanged; its DAC noise rises as much)")
    lh = sub.add_parser("lmi-hard", help="LMI on ill-conditioned plants vs SB10FD / hinfsyn / SOF (AB13DD-scored)")
    lh.add_argument("--out", default="results/lmi-hard")
    lh.add_argument("--random", type=int, default=200, help="seeded random plants")
    lh.add_argument("--sof-starts", type=int, default=5, help="starts of the static-gain reference tune")
    lh.add_argument("--seed", type=int, default=0)
    lh.add_argument("--max-order", type=int, default=12,
                    help="random plants have 2 to this many states (issue 33 widens to 20)")
    lh.add_argument("--gamma-decades", type=float, default=2.0,
                    help="disturbance and performance blocks each scaled by up to 10^this "
                         "(optimal gamma up to ~10^(2 x this + 2); 3.5: up to ~1e7)")
    lh.add_argument("--random-only", action="store_true",
                    help="only the random plants (not robust_siso, COMPleib, the mixed case)")
    mu = sub.add_parser("mutation", help="mutation score of the norms, LMI and gradient modules (mutmut)")
    mu.add_argument("--out", default="results/mutation")
    mu.add_argument("--modules", nargs="+", default=["norms", "lmi", "gradients"],
                    choices=["norms", "lmi", "gradients"])
    mu.add_argument("--sample", type=int, default=0,
                    help="seeded random sample of this many mutants per module (0: all)")
    mu.add_argument("--seed", type=int, default=0)
    mu.add_argument("--workdir", default=None, help="scratch folder for mutmut (default: a new temp dir;"
                    " an earlier one resumes)")
    mu.add_argument("--max-children", type=int, default=1, help="mutants run in parallel")
    mu.add_argument("--no-second-pass", action="store_true",
                    help="do not rerun survivors against the module's other test files")
    vs = sub.add_parser("versus", help="COMPleib SOF: this tree against an earlier commit "
                        "(a git worktree), plant by plant in one run")
    vs.add_argument("--baseline", required=True, help="the earlier commit (any git revision)")
    vs.add_argument("--out", default="results/versus", help="folder for the JSON and CSV")
    vs.add_argument("--max-nx", type=int, default=20, help="plants with at most this many states")
    vs.add_argument("--plants", nargs="*", default=None, help="COMPleib names (default: every "
                    "plant up to --max-nx states)")
    vs.add_argument("--starts", type=int, default=5, help="random starts of each tune")
    vs.add_argument("--jobs", type=int, default=2, help="processes for the starts (n_jobs)")
    vs.add_argument("--seed", type=int, default=0, help="seed of the random starts")
    vs.add_argument("--default-call", action="store_true",
                    help="tune(prob, order=0, seed=SEED) only: each tree's defaults")
    pf = sub.add_parser("profiles", help="where the time goes: hinfnorm at n = 60 and one ET-LF "
                        "tune iteration, this tree against an earlier commit")
    pf.add_argument("--baseline", default=None, help="the earlier commit (default: this tree only)")
    pf.add_argument("--out", default="results/profiles", help="folder for profiles.json")
    pf.add_argument("--calls", type=int, default=50, help="hinfnorm calls profiled")
    pf.add_argument("--iterations", type=int, default=5, help="tune iterations profiled")
    pf.add_argument("--rounds", type=int, default=5,
                    help="profiles of each tree, alternating (the fastest round is kept)")
    dt = sub.add_parser("docs-tables", help="the measurement tables of docs/studies.rst from the "
                        "studies' JSON in docs/measurements (--run: run the studies first)")
    dt.add_argument("--run", action="store_true", help="run each study with its recorded command")
    dt.add_argument("--check", action="store_true",
                    help="exit 1 where a table differs from what its JSON gives (writes nothing)")
    dt.add_argument("--only", nargs="+", default=None, choices=["bench-norms", "cost-growth",
                                                                "compleib-sof", "lmi-hard",
                                                                "versus-sof", "versus-default",
                                                                "profiles"])
    return p


#: study → module of this package whose ``main(args)`` runs it (imported on demand)
MODULES = {"bench-norms": "bench_norms", "sweep": "sweep", "cost-growth": "cost_growth",
           "etlf-lmi": "etlf_lmi", "etlf-robust": "etlf_robust", "conservatism": "conservatism", "compleib": "compleib_study",
           "lmi-compleib": "lmi_studies", "lmi-hard": "lmi_hard", "lmi-tradeoff": "lmi_studies", "lmi-scaling": "lmi_studies",
           "mutation": "mutation", "docs-tables": "docs_tables", "versus": "versus",
           "profiles": "profiles"}


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        # every argument checked before any computation: the output folder, the sweep's values
        if getattr(args, "out", None) is not None:
            from ._io import output_dir
            output_dir(args.out)
        if args.study == "sweep":
            from .sweep import canonical_value
            for v in args.values:
                canonical_value(args.param, v)
        rc = importlib.import_module(f".{MODULES[args.study]}", __package__).main(args)
    except H2HinfError as exc:          # bad values reach the library's checks: say it as argparse does
        parser.exit(2, f"{parser.prog}: error: {exc}\n")
    return rc if isinstance(rc, int) else 0


if __name__ == "__main__":
    sys.exit(main())
