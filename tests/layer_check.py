#!/usr/bin/env python3
"""The house's layer rules, checked on the sources (README, "The map of the house").

Each room of sim/ and optim/ may include only the rooms below it (ROOMS); no two modules (a
header with its source) include each other, directly or round a longer cycle; only the rooms
named in LIBRARIES include those libraries. Prints every breach with its file and line, and
exits 1 if there is any. Usage: layer_check.py [SOURCE_DIR]
"""
import os
import re
import sys

# Room -> the rooms it may include (itself always). Bottom to top.
ROOMS = {
    "sim/model": [],
    "sim/forces": ["sim/model"],
    "sim/step": ["sim/model", "sim/forces"],
    "sim/shapes": ["sim/model", "sim/forces"],
    "sim/run": ["sim/model", "sim/forces", "sim/step", "sim/shapes"],
    "sim/io": ["sim/model", "sim/forces", "sim/step", "sim/shapes", "sim/run"],
    "sim/scenes": ["sim/model", "sim/forces", "sim/step", "sim/shapes", "sim/run", "sim/io"],
    "optim/parallel": ["sim/model"],
    "optim/calibrate": ["sim/*", "optim/parallel"],
    "optim/search": ["sim/*", "optim/parallel", "optim/calibrate"],
    "optim/sensitivity": ["sim/*", "optim/parallel", "optim/calibrate", "optim/search"],
    # The programs over the libraries: anything of sim/ and optim/, never each other.
    "tools/cli": ["sim/*", "optim/*"],
    "tools/bench": ["sim/*", "optim/*"],
    "python": ["sim/*", "optim/*"],
}

# Library include prefix -> the rooms that may include it (prefix match on the file's path).
# sim/shapes/threads.cpp: a thread-held shape is the static equilibrium of the ring with its
# threads, a least-squares problem solved with Ceres; every other use of Ceres is in optim/.
LIBRARIES = {
    "nlohmann/": ["sim/io/", "optim/", "tools/", "python/", "tests/"],
    "ceres/": ["sim/shapes/threads.cpp", "optim/", "tests/"],
    "nlopt": ["optim/search/"],
    "mpi.h": ["optim/parallel/", "tools/cli/", "tests/"],
    "CLI/": ["tools/cli/", "tools/bench/"],
    "pybind11/": ["python/"],
}

INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')

# No function of the libraries longer than this, unless the comment above it says it is a
# numerical kernel and why it is kept whole.
MAX_FUNCTION_LINES = 120
FUNCTION_START = re.compile(r"^[A-Za-z][^;{}]*\(")


def room_of(path):
    for room in sorted(ROOMS, key=len, reverse=True):
        if path.startswith(room + "/"):
            return room
    return None


def allowed(room, target_room):
    if target_room == room:
        return True
    for rule in ROOMS[room]:
        if rule.endswith("/*") and target_room.startswith(rule[:-1]):
            return True
        if rule == target_room:
            return True
    return False


def sources(root):
    for top in ("sim", "optim", "tools", "python", "tests"):
        for folder, _, files in os.walk(os.path.join(root, top)):
            for name in files:
                if name.endswith((".hpp", ".cpp", ".in")):
                    yield os.path.relpath(os.path.join(folder, name), root)


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    breaches = []
    depends = {}  # module (path without extension) -> modules it includes
    for path in sorted(sources(root)):
        room = room_of(path)
        module = os.path.splitext(path)[0]
        with open(os.path.join(root, path), encoding="utf-8") as text:
            for number, line in enumerate(text, 1):
                match = INCLUDE.match(line)
                if not match:
                    continue
                bracket, name = match.groups()
                where = f"{path}:{number}"
                if name.startswith("ringjump/"):
                    target = name[len("ringjump/"):]
                    if not os.path.exists(os.path.join(root, target)):
                        breaches.append(f"{where}: includes {name}, which does not exist")
                        continue
                    target_room = room_of(target)
                    if target_room is None:
                        breaches.append(f"{where}: includes {name}, which is in no library room")
                    elif room is not None and not allowed(room, target_room):
                        breaches.append(f"{where}: {room} includes {target_room} ({name}), "
                                        f"which is not below it")
                    depends.setdefault(module, set()).add(os.path.splitext(target)[0])
                elif bracket == '"' and room is not None and room.startswith(("sim/", "optim/")):
                    breaches.append(f'{where}: includes "{name}"; a library header is included '
                                    f"by its layer, <ringjump/ROOM/NAME.hpp>")
                for library, rooms in LIBRARIES.items():
                    if name.startswith(library) and not any(path.startswith(r) for r in rooms):
                        breaches.append(f"{where}: includes {name}; only {', '.join(rooms)} may")
    breaches += cycles(depends)
    breaches += long_functions(root)
    for breach in breaches:
        print(breach)
    modules = len({m for m in depends} | {t for ts in depends.values() for t in ts})
    print(f"layer check: {modules} modules, {len(breaches)} breaches")
    return 1 if breaches else 0


def long_functions(root):
    """Functions of sim/ and optim/ over MAX_FUNCTION_LINES lines (from the signature's first
    line to the closing brace at column 0) without a 'numerical kernel' comment just above."""
    found = []
    for path in sorted(sources(root)):
        if not path.startswith(("sim/", "optim/")) or not path.endswith(".cpp"):
            continue
        with open(os.path.join(root, path), encoding="utf-8") as text:
            lines = text.read().split("\n")
        i = 0
        while i < len(lines):
            if not FUNCTION_START.match(lines[i]) or lines[i].startswith(("namespace", "struct", "class", "using", "template", "#")):
                i += 1
                continue
            opening = i
            while opening < len(lines) and not lines[opening].rstrip().endswith("{") and ";" not in lines[opening]:
                opening += 1
            if opening >= len(lines) or ";" in lines[opening]:
                i = opening + 1
                continue
            end = opening + 1
            while end < len(lines) and lines[end] != "}":
                end += 1
            length = end - i + 1
            above = " ".join(lines[max(0, i - 4):i])
            if length > MAX_FUNCTION_LINES and "numerical kernel" not in above:
                found.append(f"{path}:{i + 1}: a function of {length} lines (at most {MAX_FUNCTION_LINES}, "
                             f"or a comment above saying it is a numerical kernel and why)")
            i = end + 1
    return found


def cycles(depends):
    """Every module that reaches itself through the includes, once per cycle found."""
    found, state = [], {}

    def visit(module, trail):
        state[module] = "open"
        for target in sorted(depends.get(module, ())):
            if target == module:
                continue
            if state.get(target) == "open":
                loop = trail[trail.index(target):] + [target]
                found.append("module cycle: " + " -> ".join(loop))
            elif target not in state:
                visit(target, trail + [target])
        state[module] = "done"

    for module in sorted(depends):
        if module not in state:
            visit(module, [module])
    return found


if __name__ == "__main__":
    sys.exit(main())
