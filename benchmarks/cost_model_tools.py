"""Callgrind, DWARF and disassembly readers for ``benchmarks/cost_model.py``."""

from __future__ import annotations

import re
import subprocess
from collections import defaultdict
from pathlib import Path

# ---------------------------------------------------------------------------------------------
# callgrind output


def parse_callgrind(path: Path):
    """Self cost per (object, function, address) and call edges (site address, callee,
    calls, inclusive cost) of a ``--dump-instr=yes`` callgrind file (positions: instr line)."""
    names = {"ob": {}, "fl": {}, "fn": {}}
    kind_of = {
        "ob": "ob",
        "cob": "ob",
        "fl": "fl",
        "fi": "fl",
        "fe": "fl",
        "cfi": "fl",
        "cfl": "fl",
        "fn": "fn",
        "cfn": "fn",
    }
    selfc = defaultdict(lambda: defaultdict(int))
    calls = defaultdict(list)
    ob = fn = None
    cob = cfn = None
    pending_call = None
    last = [0, 0]
    summary = None

    def name(key, spec):
        m = re.match(r"\((\d+)\)(?:\s+(.*))?$", spec)
        table = names[kind_of[key]]
        if m is None:
            return spec
        if m.group(2) is not None:
            table[m.group(1)] = m.group(2)
        return table.get(m.group(1), f"({m.group(1)})")

    def position(spec, i):
        if spec == "*":
            return last[i]
        if spec.startswith(("+", "-")):
            return last[i] + int(spec)
        return int(spec, 0)

    for raw in path.read_text().splitlines():
        if not raw or raw.startswith("#"):
            continue
        if raw.startswith("summary:"):
            summary = int(raw.split()[1])
            continue
        m = re.match(r"^(ob|fl|fi|fe|fn|cob|cfi|cfl|cfn)=(.*)$", raw)
        if m:
            key, spec = m.groups()
            value = name(key, spec)
            if key == "ob":
                ob = value
            elif key == "fn":
                fn = value
                cob = cfn = None
            elif key == "cob":
                cob = value
            elif key == "cfn":
                cfn = value
            continue
        if raw.startswith("calls="):
            count, target = raw[len("calls=") :].split()[:2]
            pending_call = (int(count), cob or ob, cfn)
            continue
        if raw[0] not in "0123456789+-*":
            continue
        parts = raw.split()
        addr = position(parts[0], 0)
        line = position(parts[1], 1)
        last[0], last[1] = addr, line
        cost = int(parts[2]) if len(parts) > 2 else 0
        if pending_call is not None:
            count, callee_ob, callee = pending_call
            calls[(ob, fn)].append((addr, (callee_ob, callee), count, cost))
            pending_call = None
            cob = cfn = None
        else:
            selfc[(ob, fn)][addr] += cost
    return selfc, calls, summary


# ---------------------------------------------------------------------------------------------
# debug info and disassembly


def inline_chains(binary: Path, addrs) -> dict[int, list[tuple[str, str, int]]]:
    """Frames (function, file, line) of each address, outermost first (``addr2line -i``)."""
    addrs = sorted(addrs)
    out = subprocess.run(
        ["addr2line", "-f", "-i", "-a", "-C", "-e", str(binary)],
        input="\n".join(hex(a) for a in addrs),
        capture_output=True,
        text=True,
        check=True,
    ).stdout.splitlines()
    chains: dict[int, list] = {}
    cur = None
    i = 0
    while i < len(out):
        if out[i].startswith("0x"):
            cur = int(out[i], 16)
            chains[cur] = []
            i += 1
            continue
        func, loc = out[i], out[i + 1]
        m = re.match(r"(.*):(\d+|\?)", loc.split(" (discriminator")[0])
        file, line = (m.group(1), int(m.group(2)) if m.group(2) != "?" else 0) if m else (loc, 0)
        chains[cur].append((func, file, line))
        i += 2
    chains = {a: list(reversed(c)) for a, c in chains.items()}
    # LLVM gives merged instructions line 0 ("?"); take the line of the nearest preceding
    # instruction with the same enclosing functions (code is laid out mostly in source
    # order within a loop body). What stays unknown is reported as "no line info".
    last: dict[tuple, int] = {}
    for addr in sorted(chains):
        c = chains[addr]
        for d, (func, file, line) in enumerate(c):
            key = tuple(f for f, _, _ in c[: d + 1])
            if line == 0 and key in last:
                c[d] = (func, file, last[key])
            elif line:
                last[key] = line
    return chains


FP_ARITH = re.compile(
    r"^v?(add|sub|mul|div|sqrt|min|max)(s|p)d$|^v?f(n?m)(add|sub)(132|213|231)(s|p)d$"
)


def fp_kind(mnemonic: str, operands: str) -> tuple[str, int, int] | None:
    """(class, lanes, flops per lane) of a double-precision FP arithmetic instruction."""
    m = FP_ARITH.match(mnemonic)
    if not m:
        return None
    fma = m.group(3) is not None
    packed = (m.group(6) if fma else m.group(2)) == "p"
    lanes = 1
    if packed:
        lanes = 8 if "%zmm" in operands else 4 if "%ymm" in operands else 2
    op = "fma" if fma else m.group(1)
    return (op, lanes, 2 if fma else 1)


def disassemble(binary: Path) -> dict[int, tuple[str, str]]:
    out = subprocess.run(
        ["objdump", "-d", "--no-show-raw-insn", str(binary)],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    insns = {}
    for line in out.splitlines():
        m = re.match(r"^\s*([0-9a-f]+):\s+(\S+)\s*(.*)$", line)
        if m:
            insns[int(m.group(1), 16)] = (m.group(2), m.group(3))
    return insns
