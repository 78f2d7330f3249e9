"""Mutation score of the numerical modules: how many deliberate small bugs the suite catches.

``python -m compare mutation --out DIR [--modules norms lmi gradients] [--sample N] [--seed S]``
copies the three packages, ``tests/`` and ``pyproject.toml`` to a scratch folder per
module and runs `mutmut <https://github.com/boxed/mutmut>`_ there (``pip install
".[mutation]"``) with a ``[tool.mutmut]`` section written for that module
(:data:`MODULES`): every mutant (an operator, a comparison, a constant, a string or
an argument changed in one function of the module) runs the tests of the module's
test files that call the mutated function (mutmut's map of tests to functions),
stopping at the first failure.  A mutant is *killed* when a test fails (or it
times out), *survived* when they all pass, *no tests* when no selected test calls
its function.  A survivor then runs against the other test files that exercise the module
(:data:`SECOND_PASS`, the *second pass*): a mutant one of them catches is caught by the
suite, and ``score_suite`` counts it as killed.

Mutants run in a seeded random order, ``mutation.json`` rewritten every ten, so a
run stopped early has scored a random subset.  ``--sample N`` runs a seeded random
sample of ``N`` mutants per module
(``0``: all of them; a surviving LMI mutant takes ~2 min of tests, a norm one ~1 min).  The
score is ``killed / (killed + survived)`` with a 95 % Wilson interval when
sampled; ``no tests`` mutants are listed apart (their functions are exercised
by other test files).  Writes ``mutation.json`` (per module: counts, score,
every survivor with its diff) and prints a markdown table.

This is a study, not a test: it takes tens of minutes to hours, and its
survivors need reading — an equivalent mutant (a message text, a tolerance
that only moves the last digit, a branch that the code after it makes
redundant) cannot be killed by any test.
"""

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from ._io import write_atomic

#: module key → (file mutated, the mangled-name prefix mutmut gives its functions, the test
#: files whose tests score its mutants: the norms against AB13DD, grids and 40-digit peaks,
#: the LMI against published values and SLICOT synthesis, the gradients against finite
#: differences)
MODULES = {
    "norms": ("h2hinf/_norms.py", "h2hinf._norms.", ["tests/test_norms.py", "tests/test_stability.py"]),
    # the LMI selection leaves out the three largest Riccati-agreement plants (103 s of the
    # file's 238 s in one process; the same assertions as the other 9 regular plants): a
    # surviving mutant then costs ~2 min instead of ~4
    "lmi": ("lmi/_synthesis.py", "lmi._synthesis.",
            ["tests/test_lmi.py", "-k", "not JE3 and not HE7 and not HE6"]),
    "gradients": ("nonsmooth/_closedloop.py", "nonsmooth._closedloop.",
                  ["tests/test_nonsmooth_gradients.py"]),
}
#: module key → (other test files that exercise it, words that mark a test calling it): a
#: survivor of the module's own selection runs those files' tests whose source (or that of a
#: helper of the file they call) has one of the words — the *second pass*, since a mutant
#: that one of them catches is caught by the suite
SECOND_PASS = {
    "norms": (["tests/test_problem.py", "tests/test_api.py"],
              ("hinfnorm", "h2norm", "hinf_peaks", "h2_gramians", "freqresp", "is_stable")),
    "lmi": (["tests/test_api.py", "tests/test_reliability.py", "tests/test_bounds.py",
             "tests/test_model_set.py"],
            ("lmi.", "synthesize")),
    "gradients": (["tests/test_nonsmooth.py", "tests/test_fixed_modes.py"],
                  ("nonsmooth.tune", "ClosedLoopMap")),
}

_ROOT = Path(__file__).resolve().parent.parent
_COPY = ("h2hinf", "lmi", "nonsmooth", "tests", "pyproject.toml")
_LINE = re.compile(r"^\s*(\S+): (killed|survived|no tests|timeout|suspicious|skipped|not checked|"
                   r"caught by type check|segfault)\s*$")


def second_pass_tests(module, root=None):
    """The second pass's pytest node ids for ``module`` (see :data:`SECOND_PASS`)."""
    import ast
    files, words = SECOND_PASS[module]
    root = Path(root) if root is not None else _ROOT
    ids = []
    for f in files:
        src = (root / f).read_text()
        funcs = [n for n in ast.parse(src).body if isinstance(n, ast.FunctionDef)]
        seg = {n.name: ast.get_source_segment(src, n) for n in funcs}
        marked = {name for name, s in seg.items() if any(w in s for w in words)}
        helpers = {name for name in marked if not name.startswith("test_")}
        ids += [f"{f}::{name}" for name, s in seg.items() if name.startswith("test_")
                and (name in marked or any(h + "(" in s for h in helpers))]
    return ids


def _mutmut(work, *args, env=None, check=True, stderr=False):
    cmd = [sys.executable, "-m", "mutmut", *args]
    r = subprocess.run(cmd, cwd=work, env=env, capture_output=True, text=True)
    if check and r.returncode not in (0, 1):
        raise RuntimeError(f"{' '.join(cmd)} exited {r.returncode}: {r.stderr[-2000:]}")
    return r.stdout + (r.stderr if stderr else "")


def results(work):
    """``{mutant name: status}`` from ``mutmut results --all true``."""
    out = {}
    for line in _mutmut(work, "results", "--all", "true").splitlines():
        m = _LINE.match(line)
        if m:
            out[m.group(1)] = m.group(2)
    return out


def wilson(k, n, z=1.959963984540054):
    """95 % Wilson score interval of a proportion ``k/n`` (``z`` the normal 97.5 % quantile)."""
    if n == 0:
        return (float("nan"), float("nan"))
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (float(max(c - h, 0.0)), float(min(c + h, 1.0)))


def kind(diff):
    """A first sorting of a survivor by what its diff changes: ``string``, ``number`` or ``code``."""
    minus = [ln[1:] for ln in diff.splitlines() if ln.startswith("-") and not ln.startswith("---")]
    plus = [ln[1:] for ln in diff.splitlines() if ln.startswith("+") and not ln.startswith("+++")]
    if len(minus) == 1 and len(plus) == 1:
        strip = lambda s, pat: re.sub(pat, "", s)
        str_pat = r"(\"[^\"]*\"|'[^']*')"
        if strip(minus[0], str_pat) == strip(plus[0], str_pat) and minus[0] != plus[0]:
            return "string"
        num_pat = r"\b\d+(\.\d*)?(e[-+]?\d+)?\b"
        if strip(minus[0], num_pat) == strip(plus[0], num_pat) and minus[0] != plus[0]:
            return "number"
    return "code"


def _config(module):
    path, _, tests = MODULES[module]
    q = lambda xs: "[" + ", ".join(f'"{x}"' for x in xs) + "]"
    return ("\n[tool.mutmut]\n"
            f"source_paths = {q(['h2hinf/', 'lmi/', 'nonsmooth/'])}\n"
            f"only_mutate = {q([path])}\n"
            f"pytest_add_cli_args_test_selection = {q(tests)}\n"
            # -n 0: in one process (the suite's addopts spread it over every core with xdist;
            # mutmut runs and maps tests in its own process)
            f"pytest_add_cli_args = {q(['-p', 'no:cacheprovider', '-q', '-x', '-n', '0'])}\n")


def _prepare(work, module):
    """A scratch copy of the tree whose ``pyproject.toml`` configures mutmut for ``module``."""
    work.mkdir(parents=True, exist_ok=True)
    for name in _COPY:
        src, dst = _ROOT / name, work / name
        if dst.exists():
            continue
        (shutil.copytree(src, dst, ignore=shutil.ignore_patterns("__pycache__"))
         if src.is_dir() else shutil.copy2(src, dst))
    text = (work / "pyproject.toml").read_text()
    if "[tool.mutmut]" not in text:
        (work / "pyproject.toml").write_text(text + _config(module))


def second_pass(work, mutant, tests, env=None):
    """Run ``tests`` (pytest arguments) on one mutant in mutmut's ``mutants`` folder, the
    mutant switched on as mutmut does (``MUTANT_UNDER_TEST``).  Returns ``(killed, first
    failing test or None)``."""
    env = dict(os.environ if env is None else env, MUTANT_UNDER_TEST=mutant)
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider",
                        "-n", "0", *tests], cwd=Path(work) / "mutants", env=env,
                       capture_output=True, text=True)
    failed = [ln.split(" ", 1)[1].split(" - ")[0] for ln in r.stdout.splitlines()
              if ln.startswith(("FAILED ", "ERROR "))]
    return r.returncode != 0, (failed[0] if failed else None)


def run_module(module, sample=0, seed=0, workdir=None, max_children=1, progress=print,
               batch=10, on_batch=None, rescore=True):
    """Run mutmut on ``module`` in a scratch copy; its counts, score and survivors.

    Mutants run in batches of ``batch`` in a seeded random order; ``on_batch(summary)``
    after each (the study writes its JSON there, so a stopped run keeps what it scored).
    With ``rescore``, each survivor is then run against :data:`SECOND_PASS` (its result in
    the survivor's ``second_pass`` entry, the suite's score in ``score_suite``).
    """
    work = Path(workdir or tempfile.mkdtemp(prefix=f"h2hinf-mutation-{module}-"))
    _prepare(work, module)
    # the tests' data folder as the tree's own tests would find it (tests/conftest.py), and CI
    # set so that a missing file fails the map's run instead of skipping its tests
    env = dict(os.environ, CI=os.environ.get("CI", "true"),
               H2HINF_DATA=os.environ.get("H2HINF_DATA", str(_ROOT.parent / "shared" / "data")))
    progress(f"{module}: mutmut in {work}: generating mutants and the map of tests")
    # a pattern that matches no mutant: generation and the test map only
    out = _mutmut(work, "run", "--max-children", str(max_children), "__none__", env=env,
                  check=False, stderr=True)
    if "failed to collect stats" in out:
        raise RuntimeError("mutmut: the selected tests fail on the unmutated code, so no mutant "
                           f"can be scored; run them in {work / 'mutants'} to see why:\n{out[-2000:]}")
    prefix = MODULES[module][1]
    names = sorted(k for k in results(work) if k.startswith(prefix))
    total = len(names)
    # a seeded random order (and sample): a run stopped early has scored a random subset
    names = np.random.default_rng(seed).permutation(names).tolist()
    if sample and total > sample:
        names = names[:sample]
    progress(f"{module}: {len(names)} of {total} mutants")
    res, diffs, passes = None, {}, {}
    rerun = second_pass_tests(module, work) if rescore else []
    for i in range(0, len(names), batch):
        _mutmut(work, "run", "--max-children", str(max_children), *names[i:i + batch], env=env,
                check=False)
        if rescore:
            status = results(work)
            for n in names[i:i + batch]:
                if status.get(n) == "survived" and n not in passes:
                    passes[n] = second_pass(work, n, rerun, env)
        res = _summary(work, module, names[:i + batch], total, diffs, passes)
        progress(f"{module}: ran {res['mutants']}/{len(names)}: {res['killed']} killed, "
                 f"{res['survived']} survived")
        if on_batch is not None:
            on_batch(res)
    return res if res is not None else _summary(work, module, [], total, diffs, passes)


def _summary(work, module, names, total, diffs, passes=None):
    """Counts and survivors of ``names``; ``diffs`` caches each survivor's ``mutmut show``,
    ``passes`` holds the second pass's ``(killed, test)`` of the survivors it ran."""
    passes = {} if passes is None else passes
    status = results(work)
    st = {n: status.get(n, "not checked") for n in names}
    killed = sum(s in ("killed", "timeout", "segfault") for s in st.values())
    survived = [n for n, s in st.items() if s == "survived"]
    lo, hi = wilson(killed, killed + len(survived))
    surv = []
    for n in survived:
        if n not in diffs:
            diffs[n] = _mutmut(work, "show", n, check=False)
        diff = diffs[n]
        entry = {"mutant": n, "kind": kind(diff), "diff": diff.strip()}
        if n in passes:
            entry["second_pass"] = {"killed": passes[n][0], "by": passes[n][1]}
        surv.append(entry)
    later = sum(bool(s.get("second_pass", {}).get("killed")) for s in surv)
    lo2, hi2 = wilson(killed + later, killed + len(survived))
    return {"file": MODULES[module][0], "tests": MODULES[module][2], "mutants_in_file": total,
            "mutants": len(st), "killed": killed, "survived": len(survived),
            "no_tests": sum(s == "no tests" for s in st.values()),
            "not_checked": sum(s == "not checked" for s in st.values()),
            "score": killed / max(killed + len(survived), 1), "score_95": [lo, hi],
            "second_pass_files": SECOND_PASS[module][0], "killed_second_pass": later,
            "score_suite": (killed + later) / max(killed + len(survived), 1),
            "score_suite_95": [lo2, hi2],
            "sampled": len(st) < total, "workdir": str(work), "survivors": surv}


def run(modules=tuple(MODULES), sample=0, seed=0, workdir=None, max_children=1,
        progress=print, out=None, rescore=True):
    """:func:`run_module` for each module (scratch folders under ``workdir``); with ``out``,
    ``out/mutation.json`` is rewritten after every batch."""
    base = Path(workdir) if workdir else None
    res = {"seed": seed, "sample": sample, "modules": {}}

    def save(m, summary):
        res["modules"][m] = summary
        if out is not None:
            write_atomic(Path(out) / "mutation.json", json.dumps(res, indent=2))
    for m in modules:
        save(m, run_module(m, sample, seed, base / m if base else None, max_children, progress,
                           on_batch=lambda summary, m=m: save(m, summary), rescore=rescore))
    return res


def markdown(res):
    out = ["| module | mutants | killed | survived (string / number / code) | no tests | score "
           "| killed by the second pass | suite's score |",
           "|---|---|---|---|---|---|---|---|"]
    for m, s in res["modules"].items():
        k = [sum(v["kind"] == t for v in s["survivors"]) for t in ("string", "number", "code")]
        ci = f" ({s['score_95'][0]:.2f}–{s['score_95'][1]:.2f})" if s["sampled"] else ""
        ci2 = f" ({s['score_suite_95'][0]:.2f}–{s['score_suite_95'][1]:.2f})" if s["sampled"] else ""
        out.append(f"| {m} | {s['mutants']} of {s['mutants_in_file']} | {s['killed']} | {s['survived']} ({k[0]} / {k[1]} / "
                   f"{k[2]}) | {s['no_tests']} | {s['score']:.3f}{ci} | {s['killed_second_pass']} "
                   f"| {s['score_suite']:.3f}{ci2} |")
    return "\n".join(out)


def main(args):
    out = Path(args.out)
    res = run(modules=args.modules, sample=args.sample, seed=args.seed, workdir=args.workdir,
              max_children=args.max_children, progress=lambda s: print(s, file=sys.stderr), out=out,
              rescore=not args.no_second_pass)
    print(markdown(res))
    print(f"results: {out / 'mutation.json'}")
