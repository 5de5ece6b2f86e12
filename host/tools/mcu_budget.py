"""Budgets of the firmware image (firmware/mcu): the static stack bound from
GCC's -fcallgraph-info=su call graph, flash and RAM from the ELF's sections,
and the per-tick figures of an rcs-mcu --mcu-report. Used by tests/mcu and by
`make mcu-budgets` (docs/mcu.md)."""
import json
import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
NODE = re.compile(r'node: \{ title: "([^"]+)" label: "([^"]*)"')
EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
BYTES = re.compile(r"\\n(\d+) bytes \((static|dynamic|dynamic,bounded)\)")


def call_graph(obj_dir):
    """{function: stack bytes}, {function: set of callees}, functions without a frame
    of ours (the C library's: libm, string), from every .ci under obj_dir."""
    frames, calls = {}, {}
    for ci in Path(obj_dir).rglob("*.ci"):
        for line in ci.read_text().splitlines():
            m = NODE.match(line)
            if m:
                b = BYTES.search(m.group(2))
                if b:
                    if b.group(2) != "static":
                        raise ValueError(f"{m.group(1)}: {b.group(2)} stack frame, no static bound")
                    frames[m.group(1)] = int(b.group(1))
                continue
            m = EDGE.match(line)
            if m:
                calls.setdefault(m.group(1), set()).add(m.group(2))
    # a static function is titled FILE:NAME; calls to it name it the same way
    return frames, calls


def stack_bound(obj_dir, root, external_bytes):
    """Worst stack depth in bytes from root: its frame plus the deepest callee
    chain (no recursion allowed); each call into a function without a frame of
    ours (libm, libgcc, string) is charged external_bytes. Returns (bytes, path,
    external functions reached)."""
    frames, calls = call_graph(obj_dir)
    memo, external = {}, set()

    def worst(f, stack):
        if f in stack:
            raise ValueError(f"recursion through {f}: no static bound")
        if f in memo:
            return memo[f]
        if f not in frames:
            external.add(f)
            return external_bytes, [f]
        best, best_path = 0, []
        for g in sorted(calls.get(f, ())):
            d, p = worst(g, stack | {f})
            if d > best:
                best, best_path = d, p
        memo[f] = (frames[f] + best, [f] + best_path)
        return memo[f]

    d, path = worst(root, frozenset())
    return d, path, sorted(external)


def sections(elf):
    """{'flash_bytes': .text + .ARM.exidx + .data, 'ram_bytes': .data + .bss + .stack}."""
    out = subprocess.run(["arm-none-eabi-size", "-A", str(elf)], capture_output=True, text=True, check=True).stdout
    size = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[1].isdigit():
            size[parts[0]] = int(parts[1])
    flash = size.get(".text", 0) + size.get(".ARM.exidx", 0) + size.get(".data", 0)
    return {"flash_bytes": flash, "ram_bytes": size.get(".data", 0) + size.get(".bss", 0) + size.get(".stack", 0),
            "stack_bytes": size.get(".stack", 0)}


def heap_symbols(elf):
    """The allocator's symbols defined or referenced in the ELF."""
    out = subprocess.run(["arm-none-eabi-nm", str(elf)], capture_output=True, text=True, check=True).stdout
    names = {"malloc", "free", "calloc", "realloc", "_malloc_r", "_free_r", "_calloc_r", "_realloc_r", "_sbrk", "_sbrk_r"}
    return sorted({line.split()[-1] for line in out.splitlines() if line.split() and line.split()[-1] in names})


def tick_figures(report):
    """Instructions per tick (median over the run after its first ticks) of the
    law and of the CAN codec, from an --mcu-report."""
    r = json.loads(Path(report).read_text()) if not isinstance(report, dict) else report
    k = r["instructions_per_systick"]
    law = r["tick_systicks"]["median"] * k
    codec = r["codec_systicks"]["median"] * k
    return {"law_instructions": law, "codec_instructions": codec, "tick_instructions": law + codec,
            "tick_instructions_max": (r["tick_systicks"]["max"] + r["codec_systicks"]["max"]) * k,
            "stack_used_bytes": r["stack_used_bytes"]}
