#!/usr/bin/env python3
"""Post-build report of a firmware image: memory by region, worst-case stack frames, heap check.

Stack: GCC's -fstack-usage writes one .su file per object ("file:line:col:function<TAB>bytes<TAB>
static|dynamic|bounded"). Only the functions the image links count (matched by qualified name,
template arguments and parameters dropped, against `nm -C` of the ELF): the build tree holds the
objects of every image, and a function compiled but dropped by --gc-sections or inlined everywhere
has no frame of its own at run time. Names that cannot be matched reliably (operators, lambdas)
are kept. With --map, only the .su files of the objects the linker map lists are read. Printed: the largest single frames (max per function) and, as an upper bound without a
call graph, the sum of the N largest frames. A 'dynamic' frame (alloca/VLA) is reported as
unbounded.
Heap: the image must not link malloc/_sbrk (newlib-nano would pull them in on first use).
"""
import argparse
import os
import re
import subprocess
import sys


def linked_objects(map_path):
    """(CMake target, object file name) of every object the linker map says was linked; None
    without a map."""
    if not map_path or not os.path.exists(map_path):
        return None
    with open(map_path, errors="replace") as fh:
        text = fh.read()
    objs = set()
    for m in re.finditer(r"lib([\w.+-]+)\.a\(([^()\s]+\.obj)\)", text):  # archive members
        objs.add((m.group(1), m.group(2)))
    for m in re.finditer(r"CMakeFiles/([\w.+-]+)\.dir/(\S+?\.obj)", text):  # objects on the command line
        objs.add((m.group(1), os.path.basename(m.group(2))))
    return objs


def read_su(build_dir, objs=None):
    frames = {}
    dynamic = []
    for root, _, files in os.walk(build_dir):
        for f in files:
            if not f.endswith(".su"):
                continue
            if objs is not None:  # only the objects this image links (foo.cpp.su beside foo.cpp.obj)
                t = re.search(r"CMakeFiles/([^/]+)\.dir(/|$)", root.replace(os.sep, "/"))
                if t and (t.group(1), f[:-3] + ".obj") not in objs:
                    continue
            with open(os.path.join(root, f), errors="replace") as fh:
                for line in fh:
                    parts = line.rstrip("\n").split("\t")
                    if len(parts) < 3:
                        continue
                    where, size, kind = parts[0], int(parts[1]), parts[2]
                    name = where.split(":", 3)[-1] if where.count(":") >= 3 else where
                    src = where.split(":", 1)[0]
                    key = (name, os.path.basename(src))
                    frames[key] = max(frames.get(key, 0), size)
                    if "dynamic" in kind and "bounded" not in kind:
                        dynamic.append(name)
    return frames, dynamic


def strip_templates(name):
    out, depth = [], 0
    for ch in name:
        if ch == "<":
            depth += 1
        elif ch == ">" and depth > 0:
            depth -= 1
        elif depth == 0:
            out.append(ch)
    return "".join(out)


def base_name(sig):
    """'void ns::C<S>::f(int) [with S = float]' -> 'ns::C::f'; None when not reliably matchable."""
    if "operator" in sig or "lambda" in sig or "{" in sig:
        return None
    s = strip_templates(sig.split(" [with ", 1)[0])
    s = s.split("(", 1)[0].strip()
    return s.split()[-1] if s else None


def linked_names(nm, elf):
    """base name -> the scalar types (float, double) its linked instantiations are of."""
    out = subprocess.run([nm, "-C", elf], capture_output=True, text=True, check=True).stdout
    names = {}
    for line in out.splitlines():
        parts = line.split(None, 2)
        if len(parts) == 3 and parts[1] in "tTwW":
            n = base_name(parts[2])
            if n:
                names.setdefault(n, set()).update(re.findall(r"<(float|double)\b", parts[2]))
    return names


def is_linked(sig, linked):
    n = base_name(sig)
    if n is None:
        return True  # not matchable: kept (the report stays an upper bound)
    if n not in linked:
        return False
    m = re.search(r"\[with S = (float|double)\b", sig)  # a core template of one precision
    return not (m and linked[n] and m.group(1) not in linked[n])


def section_sizes(size_tool, elf):
    out = subprocess.run([size_tool, "-A", elf], capture_output=True, text=True, check=True).stdout
    sec = {}
    for line in out.splitlines():
        m = re.match(r"^(\.\S+)\s+(\d+)\s+(\d+)", line)
        if m:
            sec[m.group(1)] = (int(m.group(2)), int(m.group(3)))
    return sec


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build_dir")
    ap.add_argument("--elf", required=True)
    ap.add_argument("--nm", default="arm-none-eabi-nm")
    ap.add_argument("--map")
    ap.add_argument("--top", type=int, default=8)
    a = ap.parse_args()
    name = os.path.basename(a.elf)

    size_tool = a.nm[:-2] + "size" if a.nm.endswith("nm") else "arm-none-eabi-size"
    sec = section_sizes(size_tool, a.elf)
    flash = sum(s for n, (s, addr) in sec.items() if 0x08000000 <= addr < 0x08100000)
    data = sec.get(".data", (0, 0))[0]
    flash += data  # load image of .data
    ram = sum(s for n, (s, addr) in sec.items() if 0x20000000 <= addr < 0x20020000)
    ccm = sum(s for n, (s, addr) in sec.items() if 0x10000000 <= addr < 0x10010000)
    stack = sec.get(".stack", (0, 0))[0]
    print(f"[{name}] flash {flash} B of 1048576 | SRAM data+bss {ram} B of 131072 | "
          f"CCM {ccm} B of 65536 (stack reserve {stack} B)")

    syms = subprocess.run([a.nm, a.elf], capture_output=True, text=True, check=True).stdout.split()
    heap = sorted(set(syms) & {"malloc", "_malloc_r", "_sbrk", "_sbrk_r", "free", "_free_r"})
    print(f"[{name}] heap: " + ("none (no malloc/_sbrk linked)" if not heap else "LINKED: " + ", ".join(heap)))

    frames, dynamic = read_su(a.build_dir, linked_objects(a.map))
    linked = linked_names(a.nm, a.elf)
    compiled = len(frames)
    frames = {k: v for k, v in frames.items() if is_linked(k[0], linked)}
    dynamic = [d for d in dynamic if is_linked(d, linked)]
    if frames:
        top = sorted(frames.items(), key=lambda kv: -kv[1])[: a.top]
        worst = top[0]
        print(f"[{name}] stack: largest frame {worst[1]} B in {worst[0][0]} ({worst[0][1]}); "
              f"sum of the {len(top)} largest frames {sum(v for _, v in top)} B (bound if they nest); "
              f"{len(frames)} linked functions of {compiled} compiled" + (f"; UNBOUNDED: {', '.join(sorted(set(dynamic)))}" if dynamic else ""))
        for (fn, src), v in top:
            print(f"    {v:6d} B  {fn[:90]}  ({src})")
    return 1 if heap else 0


if __name__ == "__main__":
    sys.exit(main())
