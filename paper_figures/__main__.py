"""``python -m paper_figures --out DIR``: regenerate the paper's figures.

Until the ET-LF pipeline lands, this runs a small end-to-end demo on a real
example (Scherer, Gahinet & Chilali 1997, Example 7) and prints its norms.
"""

import argparse
import json
import sys
from pathlib import Path

import control as ct
import numpy as np

from h2hinf import h2norm, hinfnorm


def _sgc_ex7_open_loop_channels():
    # Scherer, Gahinet & Chilali (1997), Example 7: the plant's w -> z channels
    # with u = 0 (the open loop is stable), in python-control's example form.
    A = np.array([[0, 10, 2], [-1, 1, 0], [0, 2, -5.0]])
    B1 = np.array([[1.0], [0], [1]])
    C1 = np.array([[0, 1.0, 0], [0, 0, 1], [0, 0, 0]])
    return ct.ss(A, B1, C1, np.zeros((3, 1)))


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m paper_figures", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="figures", help="output folder")
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    G = _sgc_ex7_open_loop_channels()
    poles = np.linalg.eigvals(G.A)
    res = {"example": "SGC97 Ex.7 open loop (u = 0)", "poles": [str(z) for z in poles]}
    if np.max(poles.real) < 0:
        g, w = hinfnorm(G)
        res.update(hinf=g, omega_peak=w, h2=h2norm(G))
    else:
        res.update(hinf=float("inf"), h2=float("inf"), note="open loop unstable: norms are inf")
    print(json.dumps(res, indent=2))
    (out / "demo.json").write_text(json.dumps(res, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
