#!/usr/bin/env python3
"""rcs-campaign SPEC: a campaign spec (host/scenarios/campaigns/NAME.toml) run
case by case on Dask distributed, one rcs-run per case, into one table.

The spec names a scenario, a grid over any of its keys and/or random draws
(N cases, a seed), the metrics to collect from each run's analysis, a timeout
per case and the transport (docs/campaign.md). Each case has a stable id (a
hash of its scenario, overrides and seed) and runs as `rcs-run SCENARIO --set
KEY=VALUE ...` on a worker: a LocalCluster over this machine's cores, or the
cluster of --scheduler. The output folder gets campaign.parquet and
campaign.csv (one row per case: id, overrides, seed, status, error, metrics),
cases.jsonl (the rows as they complete), campaign.png, campaign.json (the
spec's text, the commit, the runner) and cases/ID/ (each run's summary and
stderr). A rerun skips the cases already in the table.

Exit status: 0 every case has its row (failed and timed-out cases included:
see the status column; with --limit, every case that ran), 2 bad input
(spec, option; nothing was started), 4 the Dask cluster failed, 130
interrupted (the completed rows are kept)."""
import argparse
import json
import math
import os
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import scenarios  # noqa: E402
from campaign_spec import (CAMPAIGN_DIR, DEFAULT_TIMEOUT_S, BadSpec, _number, case_id, case_seed, check_cases,  # noqa: E402,F401
                           draw, expand, read_spec, scenario_path, set_args, spec_path, toml_value)

ROOT = scenarios.ROOT
CAMPAIGN_DIR = ROOT / "host" / "scenarios" / "campaigns"
EXIT_OK, EXIT_BAD_INPUT, EXIT_CLUSTER, EXIT_INTERRUPTED = 0, 2, 4, 130
# rcs-run's exit status -> the case's status (anything else: failed).
RUN_STATUS = {0: "ok", 3: "fault", 2: "bad_input"}

# The options: (flag, metavar or None for a switch, default, help). They drive
# parsing, the defaults and --help.
OPTIONS = [
    ("--out", "DIR", None, "output folder (default out/campaigns/SPEC)"),
    ("--scheduler", "ADDR", None, "a running Dask scheduler, tcp://HOST:8786 (default: a LocalCluster)"),
    ("--workers", "N", os.cpu_count() or 1, "LocalCluster worker processes, one case each (default: the cores)"),
    ("--limit", "N", None, "run at most N of the missing cases this time"),
    ("--transport", "lcm|can|batch", None, "override the spec's transport (passed to rcs-run)"),
    ("--timeout", "S", None, "override the spec's per-case timeout_s"),
    ("--retry-failed", None, False, "run the failed and timed-out cases of the table again"),
    ("--keep-logs", None, False, "keep each case's run.lcmlog (default: summary and stderr only)"),
    ("--list", None, False, "print the expanded cases (one JSON object a line) and exit"),
    ("--no-plot", None, False, "no campaign.png"),
    ("--build", "DIR", str(ROOT / "build"), "build folder of the runs' binaries (default build/)"),
    ("--runner", "CMD", None, "the command of one case (default: rcs-run of this checkout and --build)"),
]

# The spec's keys: {key: (type check, what is expected)}.


# ---------------------------------------------------------------- options

def usage_parser():
    ap = argparse.ArgumentParser(prog="rcs-campaign", add_help=True,
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 description=__doc__.split("\n\n", 1)[0],
                                 epilog=__doc__.split("\n\n", 1)[1])
    ap.add_argument("spec", metavar="SPEC", help="a name of host/scenarios/campaigns/ or a .toml file")
    for flag, meta, default, text in OPTIONS:
        if meta is None:
            ap.add_argument(flag, action="store_true", help=text)
        else:
            kind = int if meta == "N" else float if meta == "S" else str
            ap.add_argument(flag, metavar=meta, default=default, type=kind, help=text,
                            choices=meta.split("|") if "|" in meta else None)
    return ap


class _Parser(argparse.ArgumentParser):
    def error(self, message):          # one line, exit 2
        print(f"rcs-campaign: {message} (see --help)", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)


def parse(argv):
    ap = usage_parser()
    ap.__class__ = _Parser
    a = ap.parse_args(argv)
    for name in ("workers", "limit"):
        if getattr(a, name) is not None and getattr(a, name) < 1:
            raise BadSpec(f"--{name} must be >= 1")
    if a.timeout is not None and not a.timeout > 0:
        raise BadSpec("--timeout must be > 0")
    return a

def runner_command(opts):
    if opts.runner:
        return shlex.split(opts.runner)
    return [sys.executable, str(ROOT / "host/tools/rcs_run.py"),
            "--build", str(Path(opts.build).resolve())]


def transports(runner):
    """The transports the runner's --help offers (lcm, can, batch ...)."""
    try:
        p = subprocess.run(runner + ["--help"], capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired) as e:
        raise BadSpec(f"the runner {' '.join(runner)} cannot run: {e}") from None
    for line in p.stdout.splitlines():
        if line.strip().startswith("--transport"):
            return set(line.split()[1].split("|"))
    return {"lcm"}


def choose_transport(path, spec, opts, runner):
    offered = transports(runner)
    want = opts.transport or spec.get("transport")
    if want is None:
        return "batch" if "batch" in offered else "lcm"
    if want not in offered:
        raise BadSpec(f"{path}: transport: the runner offers {', '.join(sorted(offered))}, not {want}")
    return want


# ---------------------------------------------------------------- one case (on a worker)

def _die_with_parent():
    """preexec_fn: the case's rcs-run gets SIGTERM when its worker dies (Linux
    PR_SET_PDEATHSIG), and has a process group of its own for the timeout."""
    os.setsid()
    try:
        import ctypes
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)
    except (OSError, AttributeError):
        pass


def case_row(case, scenario_file, transport):
    """The columns of a case's row that say how to run it again."""
    return {"id": case["id"], "index": case["index"], "scenario": case["scenario"], "scenario_file": str(scenario_file),
            "overrides": json.dumps(case["overrides"], sort_keys=True), "seed": case["seed"], "transport": transport,
            "status": None, "rc": None, "error": "", "wall_s": None, "host": None}


def run_case(row, cmd, out, timeout_s, metrics, keep_logs, in_worker=False):
    """One case (its row's first columns, case_row): its rcs-run command, run
    with a timeout; the complete row. Self-contained (stdlib only): Dask ships
    it to the workers by value."""
    import json as _json
    import os as _os
    import signal as _signal
    import subprocess as _sp
    import sys as _sys
    import time as _time
    from pathlib import Path as _Path
    folder = _Path(out) / "cases" / row["id"]
    folder.mkdir(parents=True, exist_ok=True)
    full = list(cmd) + ["--out", str(folder)]
    row = dict(row, host=_os.uname().nodename)
    t0 = _time.monotonic()
    # in_worker (the default runner, this checkout's rcs_run.py): the case runs
    # in the worker's interpreter (its programs still in their own processes,
    # with the timeout), which saves the interpreter's start and the imports
    # of each case (0.3 of the 0.84 s of a 3 s Puma case in batch); any other
    # runner is a command.
    if in_worker:
        import contextlib as _cl
        import io as _io
        if _os.path.dirname(full[1]) not in _sys.path:
            _sys.path.insert(0, _os.path.dirname(full[1]))
        import rcs_run as _rcs_run
        o, e = _io.StringIO(), _io.StringIO()
        try:
            with _cl.redirect_stdout(o), _cl.redirect_stderr(e):
                rc = _rcs_run.main(full[2:], timeout_s=timeout_s)
        except BaseException as ex:  # noqa: BLE001 (the case fails, the worker goes on)
            rc = None
            print(f"rcs-run raised {type(ex).__name__}: {ex}", file=e)
        stdout, stderr = o.getvalue(), e.getvalue()
        if rc is None:
            row.update(status="failed", error=stderr.strip().splitlines()[-1][:500], wall_s=round(_time.monotonic() - t0, 3))
            return row
        if rc == 4 and "timed out after" in stderr:
            row.update(status="timeout", rc=rc, error=f"no result within the timeout of {timeout_s:g} s",
                       wall_s=round(_time.monotonic() - t0, 3))
            return row
    else:
        try:
            p = _sp.Popen(full, stdout=_sp.PIPE, stderr=_sp.PIPE, text=True, preexec_fn=_die_with_parent)
        except OSError as e:
            row.update(status="failed", error=f"cannot start {full[0]}: {e}", wall_s=0.0)
            return row
        try:
            stdout, stderr = p.communicate(timeout=timeout_s)
        except _sp.TimeoutExpired:
            for sig, wait in ((_signal.SIGTERM, 10), (_signal.SIGKILL, None)):
                try:
                    _os.killpg(p.pid, sig)
                except ProcessLookupError:
                    break
                try:
                    stdout, stderr = p.communicate(timeout=wait)
                    break
                except _sp.TimeoutExpired:
                    continue
            row.update(status="timeout", rc=p.returncode, error=f"no result within the timeout of {timeout_s:g} s",
                       wall_s=round(_time.monotonic() - t0, 3))
            return row
        rc = p.returncode
    row["wall_s"] = round(_time.monotonic() - t0, 3)
    row["rc"] = rc
    (folder / "stdout.txt").write_text(stdout)
    (folder / "stderr.txt").write_text(stderr)
    row["status"] = RUN_STATUS.get(rc, "failed")
    if row["status"] in ("failed", "bad_input"):
        lines = [ln for ln in stderr.strip().splitlines() if ln.strip()]
        row["error"] = (lines[-1] if lines else f"exit {rc}")[:500]
    summary = folder / "summary.json"
    if row["status"] in ("ok", "fault"):
        try:
            analysis = _json.loads(summary.read_text())["analysis"]
        except (OSError, ValueError, KeyError) as e:
            row.update(status="failed", error=f"no analysis in {summary}: {e}")
            analysis = {}
        for m in metrics:
            val = analysis.get(m)
            if isinstance(val, list):
                for j, x in enumerate(val):
                    row[f"{m}.{j}"] = x if isinstance(x, (int, float, str)) or x is None else _json.dumps(x)
            elif isinstance(val, dict):
                row[m] = _json.dumps(val)
            else:
                row[m] = val
            if m not in analysis:
                row["error"] = (row["error"] + f"; no metric {m}").lstrip("; ")
    if not keep_logs:
        for f in folder.glob("*.lcmlog"):
            f.unlink()
    return row


# ---------------------------------------------------------------- the table

def read_journal(path):
    """The rows of cases.jsonl (a line cut by a kill is dropped: that case runs again)."""
    rows = {}
    if path.exists():
        for line in path.read_text().splitlines():
            try:
                row = json.loads(line)
            except ValueError:
                continue
            rows[row["id"]] = row
    return rows


def read_table(out):
    """The rows already recorded: cases.jsonl, else campaign.parquet."""
    rows = read_journal(out / "cases.jsonl")
    if not rows and (out / "campaign.parquet").exists():
        import pandas as pd
        df = pd.read_parquet(out / "campaign.parquet")
        rows = {r["id"]: r for r in json.loads(df.to_json(orient="records"))}
    return rows


def write_table(out, rows, cases):
    """campaign.parquet and campaign.csv: the rows in the spec's case order."""
    import pandas as pd
    order = {c["id"]: c["index"] for c in cases}
    df = pd.DataFrame(sorted(rows.values(), key=lambda r: (order.get(r["id"], 1 << 30), r["id"])))
    missing = lambda v: v is None or (isinstance(v, float) and math.isnan(v))  # noqa: E731
    for col in df.columns:             # a metric of mixed types (a number here, a word there): its text
        kinds = {type(v) for v in df[col] if not missing(v)}
        if len(kinds - {int, float}) and len(kinds) > 1:
            df[col] = [None if missing(v) else str(v) for v in df[col]]
    tmp = out / "campaign.parquet.tmp"
    df.to_parquet(tmp, index=False)
    tmp.replace(out / "campaign.parquet")
    df.to_csv(out / "campaign.csv", index=False)
    return df


def write_plot(out, df, spec, cases):
    """campaign.png: each metric against the first varied key (spec plot.x), or
    its histogram when no key varies; failed and timed-out cases marked on the axis."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    metric_cols = [c for c in df.columns if any(c == m or c.startswith(m + ".") for m in spec["metrics"])]
    import pandas as pd
    metric_cols = [c for c in metric_cols if pd.api.types.is_numeric_dtype(df[c])]
    if spec.get("plot", {}).get("y"):
        metric_cols = [c for c in metric_cols if c.startswith(spec["plot"]["y"])] or metric_cols
    if not metric_cols:
        return None
    x_key = spec.get("plot", {}).get("x") or next(iter(spec.get("grid", {})), None) or \
        next((k for k in spec.get("random", {}) if k not in ("n", "seed")), None)
    over = [json.loads(o) for o in df["overrides"]]
    xs, labels = None, None
    if x_key:
        raw = [(lambda v: v[0] if isinstance(v, list) else v)(o.get(x_key)) for o in over]
        if all(_number(v) for v in raw):
            xs = np.array(raw, dtype=float)
        else:                      # categories (strings): their positions, labelled
            labels = sorted({str(v) for v in raw})
            xs = np.array([labels.index(str(v)) for v in raw], dtype=float)
    fig, axes = plt.subplots(len(metric_cols), 1, figsize=(7, 2.6 * len(metric_cols)), squeeze=False)
    bad = df["status"].isin(["failed", "timeout", "bad_input"]).to_numpy()
    for ax, col in zip(axes[:, 0], metric_cols):
        y = df[col].to_numpy(dtype=float)
        if xs is not None:
            ok = ~bad
            ax.plot(xs[ok], y[ok], "o", ms=3, label="run")
            if bad.any():
                ax.plot(xs[bad], np.zeros(bad.sum()), "x", color="red", label="failed/timeout")
            ax.set_xlabel(x_key)
            if labels:
                ax.set_xticks(range(len(labels)), labels)
            if spec.get("grid", {}).get(x_key, {}) and isinstance(spec["grid"][x_key], dict) and \
                    "logspace" in spec["grid"][x_key]:
                ax.set_xscale("log")
            ax.legend(fontsize=7)
        else:
            ax.hist(y[np.isfinite(y)], bins=30)
            ax.set_xlabel(col)
        ax.set_ylabel(col)
        ax.grid(True, alpha=0.3)
    axes[0, 0].set_title(f"{spec['scenario']}: {len(df)} cases, {int(bad.sum())} failed or timed out")
    fig.tight_layout()
    path = out / "campaign.png"
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


# ---------------------------------------------------------------- Dask

def start_client(opts):
    from distributed import Client, LocalCluster
    if opts.scheduler:
        return Client(opts.scheduler, timeout="20s"), None
    cluster = LocalCluster(n_workers=opts.workers, threads_per_worker=1, processes=True, dashboard_address=None,
                           silence_logs=50)
    return Client(cluster), cluster


def run_all(todo, cmd_of, row_of, out, timeout_s, opts, rows, cases, journal, spec):
    """Every case of todo on the cluster; each row appended to the journal as it
    completes, the table rewritten every few seconds and at the end."""
    from distributed import as_completed
    client, cluster = start_client(opts)
    counts = {}
    try:
        futures = {client.submit(run_case, row_of(c), cmd_of(c), str(out), timeout_s, spec["metrics"],
                                 opts.keep_logs, opts.runner is None, key=f"case-{c['id']}-{time.time_ns()}", pure=False): c for c in todo}
        last_write = time.monotonic()
        with journal.open("a") as jf:
            for i, fut in enumerate(as_completed(futures), 1):
                try:
                    row = fut.result()
                except Exception as e:     # noqa: BLE001 (a worker lost: the case is recorded)
                    row = dict(row_of(futures[fut]), status="failed",
                               error=f"the worker failed: {type(e).__name__}: {e}"[:500])
                rows[row["id"]] = row
                jf.write(json.dumps(row) + "\n")
                jf.flush()
                counts[row["status"]] = counts.get(row["status"], 0) + 1
                tally = ", ".join(f"{n} {s}" for s, n in sorted(counts.items()))
                print(f"rcs-campaign: {i}/{len(todo)} done ({tally}); case {row['id']} {row['status']}"
                      f"{' ' + str(row.get('wall_s')) + ' s' if row.get('wall_s') is not None else ''}",
                      file=sys.stderr, flush=True)
                if time.monotonic() - last_write > 5:
                    write_table(out, rows, cases)
                    last_write = time.monotonic()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return counts


def write_meta(out, path, runner, transport, timeout_s):
    """campaign.json: what the rows do not say (the spec's text, the checkout's
    commit, the runner), from the latest start."""
    try:
        rev = subprocess.run(["git", "-C", str(ROOT), "describe", "--always", "--dirty"], capture_output=True,
                             text=True, timeout=20).stdout.strip() or None
    except (OSError, subprocess.TimeoutExpired):
        rev = None
    meta = {"spec": str(path), "spec_text": path.read_text(), "commit": rev, "runner": runner,
            "transport": transport, "timeout_s": timeout_s,
            "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    (out / "campaign.json").write_text(json.dumps(meta, indent=1) + "\n")


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    try:
        opts = parse(argv)
        path = spec_path(opts.spec)
        spec = read_spec(path)
        cases = expand(path, spec)
        scn = check_cases(path, spec, cases)
        if opts.list:
            try:
                for c in cases:
                    print(json.dumps(c, sort_keys=True))
                sys.stdout.flush()
            except BrokenPipeError:   # `--list | head`: the reader has what it wanted
                os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return EXIT_OK
        runner = runner_command(opts)
        transport = choose_transport(path, spec, opts, runner)
        timeout_s = opts.timeout or spec.get("timeout_s", DEFAULT_TIMEOUT_S)
    except BadSpec as e:
        print(f"rcs-campaign: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    out = Path(opts.out) if opts.out else ROOT / "out" / "campaigns" / path.stem
    out = out if out.is_absolute() else Path.cwd() / out
    out.mkdir(parents=True, exist_ok=True)
    rows = read_table(out)
    done = {i for i, r in rows.items() if not (opts.retry_failed and r.get("status") in ("failed", "timeout"))}
    todo = [c for c in cases if c["id"] not in done][:opts.limit]
    where = opts.scheduler or f"a LocalCluster of {opts.workers} workers"
    print(f"rcs-campaign: {path.name}: {len(cases)} cases of {scn.name} over {transport}, {len(cases) - len(todo)} "
          f"already in the table, {len(todo)} to run on {where}; output in {out}", file=sys.stderr, flush=True)
    write_meta(out, path, runner, transport, timeout_s)
    journal = out / "cases.jsonl"
    if opts.retry_failed:          # the journal keeps one row per case: the retried ones go
        journal.write_text("".join(json.dumps(r) + "\n" for i, r in rows.items() if i in done))
    extra = ["--no-plots", "--transport", transport]

    def cmd_of(case):
        return runner + [str(scn)] + set_args(case["overrides"]) + extra

    def row_of(case):
        return case_row(case, scn, transport)

    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, _interrupt)
    status = EXIT_OK
    try:
        if todo:
            run_all(todo, cmd_of, row_of, out, timeout_s, opts, rows, cases, journal, spec)
    except KeyboardInterrupt:
        print("rcs-campaign: interrupted; the completed cases are in the table, a rerun runs the rest",
              file=sys.stderr)
        status = EXIT_INTERRUPTED
    except (OSError, TimeoutError) as e:
        print(f"rcs-campaign: the Dask cluster failed: {e}", file=sys.stderr)
        status = EXIT_CLUSTER
    if rows:
        df = write_table(out, rows, cases)
        if not opts.no_plot and status == EXIT_OK:
            try:
                write_plot(out, df, spec, cases)
            except Exception as e:     # noqa: BLE001 (the table is written; the plot is a view of it)
                print(f"rcs-campaign: note: no campaign.png: {type(e).__name__}: {e}", file=sys.stderr)
    if status != EXIT_OK:
        return status
    bad = sum(1 for c in cases if rows.get(c["id"], {}).get("status") in ("failed", "timeout", "bad_input"))
    left = sum(1 for c in cases if c["id"] not in rows)
    print(f"rcs-campaign: {len(cases) - left} of {len(cases)} cases in {out / 'campaign.parquet'} and campaign.csv"
          f"{'' if opts.no_plot else ', campaign.png'}; {bad} failed or timed out"
          f"{f'; {left} left (--limit): a rerun runs them' if left else ''}", file=sys.stderr)
    return EXIT_OK


if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        print("rcs-campaign: interrupted", file=sys.stderr)
        sys.exit(EXIT_INTERRUPTED)
