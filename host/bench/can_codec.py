#!/usr/bin/env python3
"""The cost of the firmware's CAN codec (firmware/core/fw_can.c), now against
a base version from git, in one run:

  - the two codecs give the same results: `bench_can dump` of seeded random
    runs (every robot, joint count, classic and CAN FD, bad input too) must be
    identical, else exit 1;
  - instructions per tick on a Cortex-M7 (QEMU mps2-an500 under -icount,
    host/bench/bench_can_m7.c), deterministic;
  - instructions per tick on x86-64 (valgrind --tool=callgrind, Ir of the
    tick function), deterministic;
  - the median wall-time ratio base / now on this machine (not deterministic).

A tick is the firmware's side (decode the state frames, encode the command)
or the whole link (plus the plant encoding the state and decoding the
command). Prints a Markdown table; --doc writes it into a page between the
marker lines. `make bench-can` runs it.

    /usr/bin/python3 host/bench/can_codec.py [--base COMMIT] [--doc docs/can-codec.md]
"""
import argparse
import re
import shutil
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
# The bit-by-bit codec the word-wise one replaced.
DEFAULT_BASE = "ea8a2cb"
# (robot, variant, n joints, label); robot 0 arm2, 1 puma560, 2 xjoint.
CONFIGS = ((1, 1, 6, "Puma 560, CAN FD"), (1, 0, 6, "Puma 560, classic"), (0, 1, 2, "arm2, CAN FD"),
           (0, 0, 2, "arm2, classic"), (2, 1, 2, "tendon (xjoint n = 2), CAN FD"),
           (2, 0, 2, "tendon (xjoint n = 2), classic"), (2, 1, 6, "xjoint n = 6, CAN FD"))
HOST_CFLAGS = ["-std=c11", "-O2", "-Wall", "-Wextra", "-Werror"]
M7_CFLAGS = ["-std=c11", "-O2", "-mcpu=cortex-m7", "-mthumb", "-mfpu=fpv5-d16", "-mfloat-abi=hard",
             "-ffreestanding", "-fno-builtin", "-Wall", "-Wextra", "-Werror"]
QEMU = ["qemu-system-arm", "-M", "mps2-an500", "-icount", "shift=0,align=off,sleep=off", "-semihosting",
        "-nographic", "-monitor", "none", "-serial", "none", "-kernel"]
MARK_BEGIN, MARK_END = "<!-- can_codec.py table begin -->", "<!-- can_codec.py table end -->"

OPTIONS = (
    ("--build", dict(default="build", help="build folder; the binaries go to BUILD/bench/can (default build)")),
    ("--base", dict(default=DEFAULT_BASE, help=f"git commit of the codec to compare with (default {DEFAULT_BASE})")),
    ("--doc", dict(default=None, help="write the table into this Markdown page, between the marker lines")),
    ("--iters", dict(type=int, default=2000, help="ticks per measurement (default 2000)")),
    ("--reps", dict(type=int, default=21, help="wall-time repetitions, median taken (default 21)")),
    ("--seeds", dict(type=int, default=3, help="seeded random dumps compared (default 3)")),
    ("--no-m7", dict(action="store_true", help="skip the Cortex-M7 count (needs arm-none-eabi-gcc, qemu-system-arm)")),
    ("--no-callgrind", dict(action="store_true", help="skip the x86-64 count (needs valgrind)")),
)


class Failure(Exception):
    """One-line error; exit code 2 for bad input or a missing tool, 1 for a disagreement."""

    def __init__(self, msg, code=2):
        super().__init__(msg)
        self.code = code


def run(cmd, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if r.returncode != 0:
        tail = (r.stderr or r.stdout).strip().splitlines()[-3:]
        raise Failure(f"{Path(cmd[0]).name} failed ({r.returncode}): {' | '.join(tail)}")
    return r.stdout


def need(tool):
    if not shutil.which(tool):
        raise Failure(f"{tool} not found (Debian: apt-get install {'valgrind' if tool == 'valgrind' else tool})")


def codec_sources(out):
    """base and now fw_can.c; the other sources are the current ones (fw_can.h's API is unchanged)."""
    base = out / "base" / "fw_can.c"
    base.parent.mkdir(parents=True, exist_ok=True)
    return {"base": base, "now": ROOT / "firmware/core/fw_can.c"}


def build(args, out):
    srcs = codec_sources(out)
    r = subprocess.run(["git", "-C", str(ROOT), "show", f"{args.base}:firmware/core/fw_can.c"], capture_output=True,
                       text=True)
    if r.returncode != 0:
        raise Failure(f"git show {args.base}:firmware/core/fw_can.c failed: {r.stderr.strip()} "
                      "(a shallow clone lacks the base commit: git fetch --unshallow)")
    srcs["base"].write_text(r.stdout)
    inc = ["-I", str(ROOT / "firmware/core"), "-I", str(ROOT / "host/bench")]
    common = [str(ROOT / "host/bench/bench_can_tick.c"), str(ROOT / "firmware/core/fw_busload.c")]
    host, m7 = {}, {}
    for v, src in srcs.items():
        host[v] = out / v / "bench_can"
        host[v].parent.mkdir(parents=True, exist_ok=True)
        run(["gcc", *HOST_CFLAGS, *inc, str(ROOT / "host/bench/bench_can.c"), *common, str(src), "-lm", "-o",
             str(host[v])])
        if not args.no_m7:
            m7[v] = out / v / "bench_can_m7.elf"
            run(["arm-none-eabi-gcc", *M7_CFLAGS, *inc, "-nostartfiles", "-T", str(ROOT / "host/bench/bench_can_m7.ld"),
                 str(ROOT / "host/bench/bench_can_m7.c"), *common, str(src), "-lm", "-lc", "-lgcc", "-o", str(m7[v])])
    return host, m7


def compare_dumps(host, seeds):
    lines = 0
    for seed in range(1, seeds + 1):
        a = run([str(host["base"]), "dump", str(seed)]).splitlines()
        b = run([str(host["now"]), "dump", str(seed)]).splitlines()
        for i, (x, y) in enumerate(zip(a, b)):
            if x != y:
                raise Failure(f"seed {seed}, line {i + 1}: base `{x[:120]}` now `{y[:120]}`", code=1)
        if len(a) != len(b):
            raise Failure(f"seed {seed}: base {len(a)} lines, now {len(b)}", code=1)
        lines += len(a)
    return lines


def m7_counts(elf):
    r = subprocess.run(QEMU + [str(elf)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300)
    out = r.stdout   # QEMU writes the guest's semihosting output to its stderr
    if r.returncode != 0:
        raise Failure(f"{elf.name} under QEMU exited {r.returncode}: {out[-300:]}")
    counts = {}
    for line in out.splitlines():
        m = re.fullmatch(r"(\d) (\d) (\d) ([\d.]+) ([\d.]+)", line.strip())
        if m:
            counts[tuple(map(int, m.groups()[:3]))] = (float(m[4]), float(m[5]))
    if len(counts) != len(CONFIGS):
        raise Failure(f"{elf.name}: unexpected output: {out[-300:]}")
    return counts


def callgrind_ir(exe, mode, cfg, iters, tmp):
    fn = "bench_codec_tick" if mode == "tick" else "bench_link_tick"
    cg = tmp / f"callgrind.{exe.parent.name}.{mode}"
    r = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={cg}", "--collect-atstart=no",
                        f"--toggle-collect={fn}", str(exe), mode, *map(str, cfg), str(iters)],
                       capture_output=True, text=True)
    m = re.search(r"Collected : (\d+)", r.stderr)
    if r.returncode != 0 or not m:
        raise Failure(f"callgrind on {exe}: {r.stderr.strip().splitlines()[-1:]}")
    return int(m[1]) / iters


def wall_ratio(host, cfg, iters, reps):
    """Median over interleaved runs of each binary's median ns per tick."""
    ns = {"base": [], "now": []}
    for _ in range(5):
        for v in ("base", "now"):
            ns[v].append(float(run([str(host[v]), "time", *map(str, cfg), str(iters), str(reps)])))
    return statistics.median(ns["base"]), statistics.median(ns["now"])


def table(rows, args):
    head = ["configuration", "M7 base", "M7 now", "M7 link base", "M7 link now", "x86 base", "x86 now",
            "x86 link base", "x86 link now", "wall base / now"]
    out = ["| " + " | ".join(head) + " |", "|---|" + "---:|" * (len(head) - 1)]
    for r in rows:
        cells = [r["label"]]
        for key in ("m7", "m7_link", "x86", "x86_link"):
            b, n = r.get(key, (None, None))
            cells += [f"{b:,.0f}" if b is not None else "-", f"{n:,.0f}" if n is not None else "-"]
        w = r.get("wall")
        cells.append(f"{w[0] / w[1]:.1f} ({w[0]:.0f} / {w[1]:.0f} ns)" if w else "-")
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def write_doc(path, text):
    p = Path(path)
    if not p.exists():
        raise Failure(f"{p}: no such page")
    page = p.read_text()
    if MARK_BEGIN not in page or MARK_END not in page:
        raise Failure(f"{p}: the marker lines {MARK_BEGIN} / {MARK_END} are missing")
    a, rest = page.split(MARK_BEGIN, 1)
    _, b = rest.split(MARK_END, 1)
    p.write_text(a + MARK_BEGIN + "\n" + text + "\n" + MARK_END + b)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    for name, kw in OPTIONS:
        ap.add_argument(name, **kw)
    args = ap.parse_args(argv)
    try:
        if args.iters < 100 or args.reps < 1 or args.reps > 101 or args.seeds < 1:
            raise Failure("--iters must be >= 100, --reps 1..101, --seeds >= 1")
        need("gcc")
        if not args.no_m7:
            need("arm-none-eabi-gcc")
            need("qemu-system-arm")
        if not args.no_callgrind:
            need("valgrind")
        out = Path(args.build) / "bench" / "can"
        host, m7 = build(args, out)
        lines = compare_dumps(host, args.seeds)
        print(f"can_codec: base {args.base} and now agree on {lines} dump lines ({args.seeds} seeds)", file=sys.stderr)
        rows = [{"label": c[3]} for c in CONFIGS]
        if m7:
            mb, mn = m7_counts(m7["base"]), m7_counts(m7["now"])
            for r, c in zip(rows, CONFIGS):
                k = c[:3]
                r["m7"], r["m7_link"] = (mb[k][0], mn[k][0]), (mb[k][1], mn[k][1])
        for r, c in zip(rows, CONFIGS):
            if not args.no_callgrind:
                r["x86"] = tuple(callgrind_ir(host[v], "tick", c[:3], args.iters, out) for v in ("base", "now"))
                r["x86_link"] = tuple(callgrind_ir(host[v], "link", c[:3], args.iters, out) for v in ("base", "now"))
            r["wall"] = wall_ratio(host, c[:3], args.iters, args.reps)
        text = table(rows, args)
        print(text)
        if args.doc:
            write_doc(args.doc, text)
            print(f"can_codec: table written to {args.doc}", file=sys.stderr)
        return 0
    except Failure as e:
        print(f"can_codec: {e}", file=sys.stderr)
        return e.code
    except subprocess.TimeoutExpired as e:
        print(f"can_codec: {Path(e.cmd[0]).name} timed out after {e.timeout} s", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
