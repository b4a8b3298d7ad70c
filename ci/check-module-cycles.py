#!/usr/bin/env python3
"""Fails when the top-level modules of a crate import one another in a cycle.

The crates' layering is enforced by cargo; inside a crate nothing stops `a` from using `b` while
`b` uses `a`. For each crate's src/, a top-level module (a file or folder under src/) depends on
another when one of its files names `crate::<other>` outside comments and strings. Prints each
crate's verdict and, for a cycle, the modules on it.

    python3 ci/check-module-cycles.py [CRATE_DIR...]   (default: the runner crates, the model,
                                                         the control and runtime crates)

firmware/protocol is not in the default list yet: its `message` (the lockstep messages and the
`Message` enum) and `pipelined` (whose handshake wraps the lockstep one) use each other.
"""
import os
import re
import sys

DEFAULT = [
    "runner",
    "runner/scenario",
    "runner/exec",
    "runner/record",
    "runner/report",
    "runner/viz",
    "model",
    "firmware/control",
    "firmware/runtime",
]


def strip(text):
    text = re.sub(r"//[^\n]*", "", text)
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    return re.sub(r'"(\\.|[^"\\])*"', '""', text)


def module_graph(src):
    graph = {}
    for folder, _, files in os.walk(src):
        for name in files:
            if not name.endswith(".rs"):
                continue
            path = os.path.join(folder, name)
            top = os.path.relpath(path, src).split(os.sep)[0].removesuffix(".rs")
            if top in ("lib", "main"):
                continue
            text = strip(open(path, encoding="utf-8").read())
            used = set(re.findall(r"crate::(\w+)", text))
            for group in re.findall(r"crate::\{([^}]*)\}", text):
                used |= set(re.findall(r"(?:^|,)\s*(\w+)", group))
            graph.setdefault(top, set()).update(u for u in used if u != top)
    return graph


def find_cycle(graph):
    state, stack = {}, []

    def visit(node):
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if nxt not in graph:
                continue
            if state.get(nxt) == "open":
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        state[node] = "done"
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def main(crates):
    failed = False
    for crate in crates:
        cycle = find_cycle(module_graph(os.path.join(crate, "src")))
        if cycle:
            failed = True
            print(f"{crate}: module cycle {' -> '.join(cycle)}: move what both need into a leaf module")
        else:
            print(f"{crate}: no module cycle")
    return 1 if failed else 0


if __name__ == "__main__":
    os.chdir(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    sys.exit(main(sys.argv[1:] or DEFAULT))
