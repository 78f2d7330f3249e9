"""The measurement tables of ``docs/studies.rst``, generated from the studies' own output.

``python -m compare docs-tables --run`` runs each study below with its recorded command,
writing its JSON into ``docs/measurements/`` (with ``provenance.json``: the command, the
commit, the date and the run time), then rewrites each table of ``docs/studies.rst``
between its markers (``.. begin-measurements: NAME`` … ``.. end-measurements: NAME``).
Without ``--run`` it rewrites the tables from the JSON already there; ``--check`` only
says (exit code 1) whether a table differs from what its JSON gives — the test suite runs
that, so no number in a table is typed by hand.  ``--only NAME ...`` limits both to some
studies.
"""

import json
import os
import subprocess
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
MEASUREMENTS = ROOT / "docs" / "measurements"
STUDIES_RST = ROOT / "docs" / "studies.rst"

#: the last landed commit before the speed work of issue 36, which the versus and profile
#: studies measure against
BASELINE = "61b21b2"

#: name -> (JSON file in docs/measurements, the study's command line after ``python -m compare``)
STUDIES = {
    "bench-norms": ("bench_norms.json",
                    ["bench-norms", "--orders", "10", "20", "50", "100", "200", "--repeats", "15"]),
    "cost-growth": ("cost_growth.json",
                    ["cost-growth", "--orders", "10", "20", "30", "40", "50", "--plants", "3",
                     "--lmi-max-n", "50", "--maxiter", "20"]),
    "compleib-sof": ("compleib_order0.json",
                     ["compleib", "--order", "0", "--max-nx", "20", "--starts", "5",
                      "--jobs", "2", "--no-lmi"]),
    "lmi-hard": ("lmi_hard.json", ["lmi-hard", "--random", "200"]),
    "versus-sof": ("versus.json", ["versus", "--baseline", BASELINE, "--max-nx", "20",
                                   "--starts", "5", "--jobs", "2"]),
    "versus-default": ("versus_default.json",
                       ["versus", "--baseline", BASELINE, "--default-call", "--plants",
                        "AC1", "AC2", "AC3", "AC4", "AC5", "AC6", "AC7", "AC8", "AC9", "AC11",
                        "AC12", "AC15", "AC16", "AC17", "AC18"]),
    "profiles": ("profiles.json", ["profiles", "--baseline", BASELINE]),
}


def _table(header, rows):
    """An RST ``list-table`` (strings in, lines out)."""
    out = [".. list-table::", "   :header-rows: 1", ""]
    for r in [header] + rows:
        out.append(f"   * - {r[0]}")
        out += [f"     - {c}" for c in r[1:]]
    return out


def _ms(t):
    return "—" if t is None else f"{1e3 * t:.2f}"


def _s(t, digits=2):
    return "—" if t is None else f"{t:.{digits}f}"


def render_bench_norms(rows):
    quiet = {(r["n"], r.get("threads")): r for r in rows if not r.get("busy")}
    table = []
    for r in rows:
        q = quiet.get((r["n"], r.get("threads")))
        vs_quiet = _s(r["t_hinf_ours"] / q["t_hinf_ours"]) if r.get("busy") and q else "—"
        ref = (_s(r["t_reference"] / q["t_reference"]) if r.get("busy") and q
               and "t_reference" in r else "—")
        table.append([str(r["n"]), str(r.get("threads", "—")), "busy" if r.get("busy") else "quiet",
                      _ms(r["t_hinf_ours"]), _ms(r.get("t_hinf_ab13dd")),
                      _s(r["t_hinf_ours"] / r["t_hinf_ab13dd"]) if "t_hinf_ab13dd" in r else "—",
                      _s(r.get("hinf_floor_ratio_vs_ab13dd")), vs_quiet, ref, f"{r.get('hinf_rel_diff', float('nan')):.1e}",
                      _ms(r["t_h2_ours"]), _ms(r.get("t_h2_ab13bd")),
                      _s(r.get("h2_time_ratio_vs_ab13bd")), _s(r.get("h2_floor_ratio_vs_ab13bd")),
                      f"{r.get('h2_rel_diff', float('nan')):.1e}"])
    return _table(["n", "BLAS threads", "beside", "hinfnorm [ms]", "AB13DD [ms]", "ratio",
                   "LAPACK floor / AB13DD", "busy / quiet", "Python work, busy / quiet",
                   "rel. diff", "h2norm [ms]", "AB13BD [ms]", "ratio", "LAPACK floor / AB13BD",
                   "rel. diff"], table)


def render_cost_growth(rows):
    data = [r for r in rows if "n" in r]
    expo = next((r["growth_exponents"] for r in rows if "growth_exponents" in r), {})
    table = [[str(r["n"]), _s(r.get("lmi_seconds")), r.get("lmi_solves", "—"),
              _s(r.get("dkpy_seconds")), _s(r.get("hinfsyn_seconds")),
              _s(r.get("tune_seconds_per_iteration"), 4)] for r in data]
    lines = _table(["n", "lmi.synthesize [s]", "solves (per plant)", "dkpy HinfSynLmi [s]",
                    "control.hinfsyn [s]", "tune, per iteration [s]"], table)
    ex = ", ".join(f"{k.replace('_seconds', '').replace('_', ' ')} {v:.2f}"
                   for k, v in expo.items() if v == v)
    return lines + ["", f"Growth exponents (``t ∝ n^p``, least squares over n ≥ 8): {ex}."]


def render_compleib(rows):
    summ = next(r for r in rows if r.get("summary"))
    plants = [r for r in rows if "value" in r]
    rel = [r["rel_to_hifoo"] for r in plants if "rel_to_hifoo" in r and r.get("success")]
    table = [["plants (nx ≤ 20)", str(summ["plants"])],
             ["solved (every constraint met, stable)", str(summ["solved"])],
             ["median time per solved plant [s]", _s(summ["median_seconds_nx_le_20"])],
             ["never below the full-order lower bound", "yes" if summ["never_below_lower_bound"]
              else "no"]]
    if rel:
        table.append(["median value / HIFOOd's − 1 (plants with a published value)",
                      f"{np.median(rel):+.1e} ({len(rel)} plants)"])
    return _table(["COMPleib static output feedback", ""], table)


def render_lmi_hard(rows):
    from .lmi_hard import summary
    s = summary(rows)
    fixed = [r for r in rows if not r["case"].startswith("random:")]
    table = [["seeded random plants (counted)", str(s["random_plants"])],
             ["successes within 1 % of the SB10FD γ-bisection",
              f"{s['random_successes_within_1pct']} of {s['random_successes']}"],
             ["largest ratio of a success", f"{s['worst_success_ratio']:.4f}"],
             ["statuses", ", ".join(f"{k} {v}" for k, v in s["random_statuses"].items())],
             ["never ``infeasible``", "yes" if s["random_never_infeasible"] else "no"],
             ["successes whose bound ≥ the grid's value (a lower bound of the norm)",
              f"{s['bound_above_grid']} of {s['successes']}"],
             ["successes whose bound ≥ AB13DD's value",
              f"{s['bound_above_ab13dd']} of {s['successes']}"],
             ["median solves, median time [s]",
              f"{s['median_solves_random']:.0f}, {s['median_seconds_random']:.2f}"]]
    for r in fixed:
        table.append([f"``{r['case']}``", f"{r['status']}, ratio {r.get('ratio', float('nan')):.4f}"])
    return _table(["LMI on ill-conditioned plants", ""], table)


def _versus_summary(s):
    def pair(a, b, fmt="{:.2f}"):
        return " / ".join("—" if v is None else fmt.format(v) for v in (a, b))
    return [["plants", str(s["plants"])],
            ["solved (every constraint met, stable): baseline / now",
             pair(s["solved_baseline"], s["solved_current"], "{}")],
            ["median time per plant solved by both [s]: baseline / now",
             pair(s["median_seconds_baseline"], s["median_seconds_current"])],
            ["median iterations (all starts): baseline / now",
             pair(s["median_nit_baseline"], s["median_nit_current"], "{:.0f}")],
            [f"same value (within {s['rtol']:g}), better, worse",
             f"{s['same_value']}, {s['better']}, {s['worse']}"],
            ["largest relative increase of a value",
             "—" if s["worst_rel_diff"] is None else f"{s['worst_rel_diff']:+.1e}"]]


def render_versus(rows):
    s = next(r for r in rows if r.get("summary"))
    return _table([f"against commit ``{s['baseline']}``", ""], _versus_summary(s))


def render_versus_default(rows):
    s = next(r for r in rows if r.get("summary"))
    lines = _table([f"``tune(prob, order=0, seed=0)``, against commit ``{s['baseline']}``", ""],
                   _versus_summary(s))

    def cell(r, key, fmt):
        return "—" if key not in r else fmt.format(r[key])
    table = [[r["plant"], cell(r["baseline"], "value", "{:.6g}"), cell(r["baseline"], "seconds", "{:.2f}"),
              cell(r["baseline"], "starts_run", "{}"), cell(r["current"], "value", "{:.6g}"),
              cell(r["current"], "seconds", "{:.2f}"), cell(r["current"], "starts_run", "{}")]
             for r in rows if "plant" in r]
    return lines + [""] + _table(["plant", "value, baseline", "[s]", "starts",
                                  "value, now", "[s]", "starts"], table)


def render_profiles(res):
    lines = []
    for which, unit in (("hinfnorm", "ms per call"), ("tune", "ms per iteration")):
        r = res[which]
        labels = [k for k in ("baseline", "current") if k in r and "error" not in r[k]]
        stages = list(r[labels[-1]]["stages"]) if labels else []
        head = {"hinfnorm": "``hinfnorm``, n = 60", "tune": "ET-LF tune, order 18"}[which]
        table = [[st] + [f"{1e3 * r[k]['stages'].get(st, float('nan')):.2f}" for k in labels]
                 for st in stages]
        table.append(["total"] + [f"{1e3 * r[k]['seconds_per_unit']:.2f}" for k in labels])
        names = {"baseline": f"``{res['baseline']}`` [{unit}]", "current": f"now [{unit}]"}
        lines += _table([head] + [names[k] for k in labels], table) + [""]
    return lines[:-1]


RENDER = {"bench-norms": render_bench_norms, "cost-growth": render_cost_growth,
          "compleib-sof": render_compleib, "lmi-hard": render_lmi_hard,
          "versus-sof": render_versus, "versus-default": render_versus_default,
          "profiles": render_profiles}


def _provenance():
    p = MEASUREMENTS / "provenance.json"
    return json.loads(p.read_text()) if p.exists() else {}


def block(name):
    """The generated lines of study ``name``: its table and where it comes from."""
    stem, argv = STUDIES[name]
    rows = json.loads((MEASUREMENTS / stem).read_text())
    prov = _provenance().get(name, {})
    lines = RENDER[name](rows)
    src = (f"Generated from ``docs/measurements/{stem}``, written by ``python -m compare "
           f"{' '.join(argv)}``")
    if prov:
        src += (f" at commit ``{prov['commit']}`` on {prov['date']} ({prov['seconds']:.0f} s, "
                f"{prov['machine']})")
    return lines + ["", src + "."]


def rewrite(text, names):
    """``text`` with the tables of ``names`` regenerated between their markers."""
    for name in names:
        begin, end = f".. begin-measurements: {name}", f".. end-measurements: {name}"
        if begin not in text:
            continue
        i, j = text.index(begin) + len(begin), text.index(end)
        text = text[:i] + "\n\n" + "\n".join(block(name)) + "\n\n" + text[j:]
    return text


def run_study(name):
    """Run study ``name`` with its recorded command into ``docs/measurements``."""
    from .__main__ import main
    stem, argv = STUDIES[name]
    t0 = time.perf_counter()
    code = main(argv + ["--out", str(MEASUREMENTS)])
    seconds = time.perf_counter() - t0
    prov = _provenance()
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                            capture_output=True, text=True).stdout.strip() or "unknown"
    dirty = subprocess.run(["git", "status", "--porcelain", "--", "h2hinf", "lmi", "nonsmooth",
                            "compare"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    if dirty:
        commit += " with uncommitted changes"
    prov[name] = {"command": "python -m compare " + " ".join(argv), "commit": commit,
                  "date": datetime.now(timezone.utc).strftime("%Y-%m-%d"),
                  "seconds": seconds, "machine": f"{os.cpu_count()} cores"}
    (MEASUREMENTS / "provenance.json").write_text(json.dumps(prov, indent=2, sort_keys=True) + "\n")
    return code


def main(args):
    names = args.only or list(STUDIES)
    if args.run:
        MEASUREMENTS.mkdir(parents=True, exist_ok=True)
        for n in names:
            print(f"[docs-tables] running {n}: python -m compare {' '.join(STUDIES[n][1])}",
                  flush=True)
            run_study(n)
    text = STUDIES_RST.read_text()
    new = rewrite(text, names)
    if args.check:
        if new != text:
            print("docs/studies.rst: tables differ from docs/measurements (run python -m compare "
                  "docs-tables)", file=sys.stderr)
            return 1
        print("docs/studies.rst: every table is what docs/measurements gives")
        return 0
    STUDIES_RST.write_text(new)
    print(f"wrote the tables of {', '.join(names)} into {STUDIES_RST}")
    return 0
