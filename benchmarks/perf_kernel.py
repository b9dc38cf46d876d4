"""Where the compiled kernel spends its time: ``perf`` samples placed on its machine code (a tool, not a test).

    python benchmarks/perf_kernel.py SharedMemory-PT-000010 [--runs 2] [--top 12]

Runs ``perf record -e cpu-clock`` on a child process that explores the MCC
instance ``--runs`` times with the compiled backend, after a warm-up run.  numba's
code has no symbols ``perf`` can read, so the child writes the machine code of
:func:`analysis.explore.compiled.kernel.expand` (its address from numba's code
library) to a file; the samples that fall in it are counted per instruction
and per 32-byte block, and the hottest blocks are printed with their
disassembly (``objdump``), the sample counts beside each instruction.

A sample is credited to the instruction *after* the one that was running
(skid): a count right after a ``prefetcht0`` or a load is time spent waiting on
it.  Needs Linux ``perf`` and ``objdump`` (binutils); neither is needed by the
project itself.  This is how the kernel work of 2026-12-17 found its hot spots
(``benchmarks/README.md``).
"""

from __future__ import annotations

import argparse
import collections
import ctypes
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

MCC = Path(__file__).resolve().parents[1].parent / "shared" / "reference" / "mcc"
CODE_BYTES = 1 << 16


def child(name: str, runs: int, out: Path) -> None:
    """Explore *name* *runs* times; write expand()'s machine code to *out*, its address beside it."""
    from analysis.explore.compiled import compiled_state_space
    from analysis.explore.compiled import kernel as K
    from cpn import pnml
    from cpn.unfold import unfold

    net = pnml.load(MCC / name / "model.pnml")
    u = unfold(net)
    compiled_state_space(net, u, max_nodes=2000, progress=False)  # numba's kernels loaded
    (sig, cres), = list(K.expand.overloads.items())[:1]
    addr = cres.library.get_pointer_to_function(cres.fndesc.llvm_func_name)
    out.write_bytes(ctypes.string_at(addr, CODE_BYTES))
    out.with_suffix(".addr").write_text(hex(addr))
    t = time.process_time()
    for _ in range(runs):
        ss = compiled_state_space(net, u, progress=False)
    print(f"{name}: {ss.num_nodes:,} states, {ss.num_arcs:,} arcs, {runs} runs in {time.process_time() - t:.2f} CPU s")


def disassembly(code: Path) -> dict[int, str]:
    text = subprocess.run(["objdump", "-D", "-b", "binary", "-mi386:x86-64", str(code)],
                          capture_output=True, text=True, check=True).stdout
    out = {}
    for line in text.splitlines():
        m = re.match(r"\s*([0-9a-f]+):\s*(?:[0-9a-f]{2} )+\s*(.*)", line)
        if m and m.group(2).strip():
            out[int(m.group(1), 16)] = m.group(2).strip()
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("instance")
    ap.add_argument("--runs", type=int, default=2)
    ap.add_argument("--top", type=int, default=12, help="hottest 32-byte blocks to print")
    ap.add_argument("--child", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        child(args.instance, args.runs, args.child)
        return 0
    for tool in ("perf", "objdump"):
        if shutil.which(tool) is None:
            sys.exit(f"perf_kernel: needs {tool!r} on the PATH (Debian: linux-perf, binutils)")
    with tempfile.TemporaryDirectory() as tmp:
        code, data = Path(tmp) / "expand.bin", Path(tmp) / "perf.data"
        subprocess.run(["perf", "record", "-q", "-e", "cpu-clock", "-F", "5000", "-o", str(data), sys.executable,
                        __file__, args.instance, "--runs", str(args.runs), "--child", str(code)],
                       check=True, env=dict(os.environ))
        base = int(code.with_suffix(".addr").read_text(), 16)
        script = subprocess.run(["perf", "script", "-i", str(data), "-F", "ip"], capture_output=True, text=True,
                                check=True).stdout
        per_ip: collections.Counter[int] = collections.Counter()
        outside = 0
        for line in script.split():
            off = int(line, 16) - base
            if 0 <= off < CODE_BYTES:
                per_ip[off] += 1
            else:
                outside += 1
        total = sum(per_ip.values())
        if not total:
            sys.exit("perf_kernel: no samples fell in expand()")
        print(f"{total} samples in expand(), {outside} elsewhere (Python, numpy, the system)")
        blocks: collections.Counter[int] = collections.Counter()
        for off, n in per_ip.items():
            blocks[off // 32 * 32] += n
        asm = disassembly(code)
        for blk, n in blocks.most_common(args.top):
            print(f"\n+{blk:#06x}: {n} samples, {100 * n / total:.1f} %")
            for off in sorted(o for o in asm if blk - 32 <= o < blk + 32):
                mark = f"{per_ip[off]:6d}" if per_ip[off] else "      "
                print(f"  {mark}  +{off:#06x}  {asm[off]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
