#!/usr/bin/env python3
"""campaign_diff: whether two rcs-campaign tables of the same spec agree, case
by case (joined on the case id): the same cases, the same status, and every
metric column equal, bit for bit. The columns that describe where and how
fast a case ran (wall_s, host) are left out. Exit 0 when they agree, 1 when
they differ (the first differences are printed), 2 on bad input."""
import argparse
import csv
import math
import sys
from pathlib import Path

SKIP = {"wall_s", "host", "index", "scenario_file"}


def read(folder):
    path = Path(folder) / "campaign.csv"
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such file")
    with open(path, newline="") as f:
        return {r["id"]: r for r in csv.DictReader(f)}


def same(a, b):
    if a == b:
        return True
    try:
        x, y = float(a), float(b)
    except ValueError:
        return False
    return (math.isnan(x) and math.isnan(y)) or x == y


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("a", help="output folder of one campaign (holds campaign.csv)")
    ap.add_argument("b", help="output folder of the other")
    ap.add_argument("--show", type=int, default=10, help="differences to print (default 10)")
    o = ap.parse_args(argv)
    try:
        a, b = read(o.a), read(o.b)
    except (OSError, csv.Error, KeyError) as e:
        print(f"campaign_diff: {e}", file=sys.stderr)
        return 2
    only_a, only_b = sorted(set(a) - set(b)), sorted(set(b) - set(a))
    cols = sorted((set(next(iter(a.values()), {})) | set(next(iter(b.values()), {}))) - SKIP)
    diffs = []
    for i in sorted(set(a) & set(b)):
        for c in cols:
            if not same(a[i].get(c, ""), b[i].get(c, "")):
                diffs.append((i, c, a[i].get(c), b[i].get(c)))
    n = len(set(a) & set(b))
    print(f"campaign_diff: {n} cases in both, {len(cols)} columns compared; {len(only_a)} only in {o.a}, "
          f"{len(only_b)} only in {o.b}; {len(diffs)} cells differ")
    for i, c, x, y in diffs[:o.show]:
        print(f"  {i} {c}: {x!r} vs {y!r}")
    return 0 if not (diffs or only_a or only_b) else 1


if __name__ == "__main__":
    sys.exit(main())
