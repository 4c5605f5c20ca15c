#!/usr/bin/env python3
"""Worst-case stack of one interrupt handler in a firmware image.

Frames of the project's own code come from GCC (-fstack-usage
-fcallgraph-info=su: one .ci file per object, with each function's frame and
its calls). Library functions the compiler only saw as calls (memcpy, sqrtf,
...) are sized from the image's disassembly: the pushes and the stack
adjustment of their prologue, and their calls, followed recursively.

Fails (exit 1) if the handler's call graph has recursion, a frame of
unbounded size, or a function it cannot size, or if the handler's worst
case plus the exception frame does not fit in the stack.

Also prints the image's flash and RAM use (arm-none-eabi-size).

usage: stack_report.py --root SysTick_Handler --elf fw.elf --objdump arm-none-eabi-objdump
                       --size arm-none-eabi-size --stack-size 8192 [--name fw_control] file.ci...
"""
import argparse
import re
import subprocess
import sys

# Exception entry on a core with an FPU and lazy stacking reserves R0-R3,
# R12, LR, PC, xPSR, S0-S15, FPSCR and a reserved word (26 words), plus one
# word of padding when SP was not 8-byte aligned.
EXCEPTION_FRAME = 26 * 4 + 4

NODE = re.compile(r'node: \{ title: "([^"]*)" label: "([^"]*)"')
EDGE = re.compile(r'edge: \{ sourcename: "([^"]*)" targetname: "([^"]*)"')
FRAME = re.compile(r'(\d+) bytes \(([a-z,]+)\)')


def parse_ci(paths):
    nodes, edges = {}, {}
    for path in paths:
        with open(path) as f:
            text = f.read()
        for title, label in NODE.findall(text):
            m = FRAME.search(label)
            pretty = label.split('\\n')[0]
            if m:
                nodes[title] = (int(m.group(1)), m.group(2), pretty)
            elif title not in nodes:
                nodes[title] = None  # external: sized from the disassembly
        for src, dst in EDGE.findall(text):
            edges.setdefault(src, []).append(dst)
    return nodes, edges


def parse_disassembly(objdump, elf):
    out = subprocess.run([objdump, '-d', '--no-show-raw-insn', elf], check=True,
                         capture_output=True, text=True).stdout
    funcs, current = {}, None
    for line in out.splitlines():
        m = re.match(r'^[0-9a-f]+ <([^>]+)>:$', line)
        if m:
            current = m.group(1)
            funcs[current] = []
            continue
        m = re.match(r'^\s+[0-9a-f]+:\s+(\S+)\s*(.*)$', line)
        if m and current:
            funcs[current].append((m.group(1), m.group(2)))
    return funcs


def register_count(operands):
    inside = re.search(r'\{([^}]*)\}', operands)
    if not inside:
        return 0
    count = 0
    for item in inside.group(1).split(','):
        item = item.strip()
        r = re.match(r'([rsd])(\d+)-[rsd](\d+)', item)
        if r:
            count += (int(r.group(3)) - int(r.group(2)) + 1) * (2 if r.group(1) == 'd' else 1)
        elif item:
            count += 2 if item.startswith('d') else 1
    return count


def disassembly_frame(insns):
    """Bytes pushed or reserved by a function's prologue, and whether its
    stack pointer moves in a way this reading cannot bound."""
    frame, unbounded = 0, False
    for op, operands in insns[:12]:
        if op in ('push', 'push.w', 'vpush') or (op.startswith('stmdb') and operands.startswith('sp!')):
            frame += 4 * register_count(operands)
        elif op in ('sub', 'sub.w', 'subw') and operands.startswith('sp, sp, #'):
            frame += int(operands.split('#')[1].split()[0], 0)
    for op, operands in insns:
        if op in ('sub', 'sub.w') and operands.startswith('sp, sp, r'):
            unbounded = True  # alloca or a variable-length array
    return frame, unbounded


def disassembly_calls(insns, funcs):
    calls = set()
    for op, operands in insns:
        m = re.search(r'<([^>+]+)>', operands)
        if not m:
            continue
        if op in ('bl', 'blx') or (op in ('b', 'b.w') and m.group(1) in funcs):
            calls.add(m.group(1))
    return calls


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--root', required=True)
    ap.add_argument('--elf', required=True)
    ap.add_argument('--objdump', required=True)
    ap.add_argument('--size', required=True)
    ap.add_argument('--stack-size', type=int, required=True)
    ap.add_argument('--name', default='image')
    ap.add_argument('ci', nargs='+')
    args = ap.parse_args()

    nodes, edges = parse_ci(args.ci)
    funcs = parse_disassembly(args.objdump, args.elf)
    problems = []

    def linked_name(title):
        return title.rsplit(':', 1)[-1]

    def size_of(title):
        """(frame bytes, description, callees) of one function."""
        info = nodes.get(title)
        if info is not None:
            frame, kind, pretty = info
            if 'dynamic' in kind and 'bounded' not in kind:
                problems.append(f'{pretty}: frame of unbounded size ({kind})')
            if len(pretty) > 110:
                pretty = pretty[:107] + '...'
            return frame, f'{pretty} [{kind}]', edges.get(title, [])
        name = linked_name(title)
        if name in funcs:
            frame, unbounded = disassembly_frame(funcs[name])
            if unbounded:
                problems.append(f'{name}: stack pointer moved by a register (alloca?)')
            return frame, f'{name} [library, from the disassembly]', sorted(disassembly_calls(funcs[name], funcs))
        if title in nodes:  # declared but not linked: inlined or folded away
            return 0, f'{name} [not in the image]', []
        problems.append(f'{title}: no frame information')
        return 0, f'{title} [unknown]', []

    memo = {}

    def worst(title, stack):
        if title in stack:
            problems.append('recursion: ' + ' -> '.join(linked_name(t) for t in stack + [title]))
            return 0, []
        if title in memo:
            return memo[title]
        frame, desc, callees = size_of(title)
        best, best_path = 0, []
        for c in callees:
            total, path = worst(c, stack + [title])
            if total > best:
                best, best_path = total, path
        memo[title] = (frame + best, [(frame, desc)] + best_path)
        return memo[title]

    sizes = subprocess.run([args.size, '-B', args.elf], check=True, capture_output=True, text=True).stdout
    text, data, bss = (int(x) for x in sizes.splitlines()[1].split()[:3])
    print(f'{args.name}: text {text} B, data {data} B, bss {bss} B: flash {text + data} B, '
          f'RAM {data + bss} B + {args.stack_size} B stack')

    if args.root not in nodes:
        print(f'{args.name}: no function {args.root} in the call graph', file=sys.stderr)
        return 1
    total, path = worst(args.root, [])
    print(f'{args.name}: worst-case stack of one {args.root} call: {total} bytes')
    for frame, desc in path:
        print(f'  {frame:6d}  {desc}')
    with_entry = total + EXCEPTION_FRAME
    print(f'{args.name}: with the exception frame ({EXCEPTION_FRAME} bytes): {with_entry} bytes '
          f'of {args.stack_size} reserved')
    if with_entry > args.stack_size:
        problems.append(f'{with_entry} bytes exceed the {args.stack_size}-byte stack')
    for p in sorted(set(problems)):
        print(f'FAIL {p}', file=sys.stderr)
    return 1 if problems else 0


if __name__ == '__main__':
    sys.exit(main())
