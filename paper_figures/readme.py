"""``python -m paper_figures.readme RESULTS README``: the README's ET-LF table, from a run.

The table between the README's two markers is written from the ``results.json`` of a run of
the default command (``python -m paper_figures --out figures``), never typed in:
``tests/test_paper_figures.py`` runs the default command and checks that the table agrees
with its results, to what a converged design guarantees on another machine (every
requirement met, the order within 2, x_rms within a factor 1.5).  ``--check`` exits 1 where
the README's table is not the one these results give.
"""

import argparse
import json
import re
import sys
from pathlib import Path

BEGIN = ("<!-- etlf-results: written by `python -m paper_figures.readme figures/results.json "
         "README.md` from a run of the default command; do not edit by hand -->")
END = "<!-- /etlf-results -->"

#: what a converged design guarantees across machines, BLAS kernels and seeds (issue 32)
ORDER_SPREAD = 2
X_RMS_RATIO = 1.5


def table(res):
    """The Markdown table of a run's ``results.json`` (a dict)."""
    t = res["stage_seconds"]
    tune = res["tune"]
    stages = ", ".join(f"{k} {t[k]:.1f}" for k in ("model", "start", "tune", "verify", "export",
                                                     "figures") if k in t)
    met = all(res["requirements"].values()) and all(res["sampled"]["requirements"].values())
    p = res["parameters"]
    rows = [
        ("controller order", f"{res['controller_order']}", "—"),
        ("x_rms, all sources [m]", f"{res['x_rms_m']:.3g}",
         f"{res['paper']['x_rms_m']:.3g} (≤ 1e-13)"),
        ("modulus margin", f"{res['modulus_margin']:.3f}", f"— (≥ {p['Wrob']:g})"),
        ("γ_dac (DAC noise / W_dac⁻¹)", f"{res['gamma_dac']:.3f}",
         f"{res['paper']['gamma_dac']} (≤ 1)"),
        ("u_rms [V]", " / ".join(f"{u:.2f}" for u in res["u_rms"]),
         " / ".join(f"{u:.1f}" for u in res["paper"]["u_rms"]) + " (≤ 10)"),
        ("every requirement met (continuous and sampled loop)", "yes" if met else "NO", ""),
        ("final tune", f"{tune['status']} ({tune['convergence']}), {tune['nit']} iterations", ""),
        ("time [s]", f"{t['total']:.0f} ({stages})", ""),
    ]
    lines = ["| | this run | paper (requirement) |", "|---|---|---|"]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in rows]
    return "\n".join(lines)


def _block(text):
    i, j = text.find(BEGIN), text.find(END)
    if i < 0 or j < i:
        raise ValueError(f"the README has no generated ET-LF block (the markers {BEGIN!r} ... "
                         f"{END!r})")
    return i + len(BEGIN), j


def current(text):
    """The README's table (between the markers)."""
    i, j = _block(text)
    return text[i:j].strip()


def values(block):
    """``(order, x_rms, every requirement met)`` read back from a table."""
    order = int(re.search(r"\| controller order \| (\d+) \|", block).group(1))
    x = float(re.search(r"\| x_rms, all sources \[m\] \| ([0-9.e+-]+) \|", block).group(1))
    met = re.search(r"\| every requirement met [^|]*\| (yes|NO) \|", block).group(1) == "yes"
    return order, x, met


def update(text, res):
    """The README text with its table replaced by the one of ``res``."""
    i, j = _block(text)
    return text[:i] + "\n" + table(res) + "\n" + text[j:]


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m paper_figures.readme", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("results", help="results.json of a run of the default command")
    ap.add_argument("readme", nargs="?", default="README.md", help="the README to update")
    ap.add_argument("--check", action="store_true",
                    help="write nothing; exit 1 where the README's table differs")
    args = ap.parse_args(argv)
    try:
        res = json.loads(Path(args.results).read_text())
        text = Path(args.readme).read_text()
        new = update(text, res)
    except (OSError, ValueError, KeyError) as exc:
        ap.exit(2, f"{ap.prog}: error: {exc}\n")
    if args.check:
        same = new == text
        print("the README's table is this run's" if same else
              "the README's table differs from this run's:\n" + table(res))
        return 0 if same else 1
    Path(args.readme).write_text(new)
    print(f"{args.readme}: ET-LF table written from {args.results}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
