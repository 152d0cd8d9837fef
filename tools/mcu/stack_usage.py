#!/usr/bin/env python3
"""The worst-case stack path of an MCU image, from the compiler's -fstack-usage
files and the linked ELF's call graph.

  tools/mcu/stack_usage.py MCU_BUILD [BOARD] [--image NAME] [--json OUT] [--check BUDGET_JSON]

Frames: every .su file of the objects the link map says were linked (the
function's frame in bytes, pushed registers included, and its qualifier:
static, dynamic or dynamic,bounded). Functions without one (newlib, libgcc,
libstdc++, assembly) get the sum of every stack decrement in their
disassembly (push, vpush, stmdb sp!, sub sp), which over-counts a function
that pushes on more than one path: an upper bound, not a guess.

Calls: arm-none-eabi-objdump -d of the ELF. bl/blx <sym> and a branch to the
start of another function (a tail call, b.w <sym>) are direct edges; blx rN,
bx rN (not lr), ldr pc are indirect calls, resolved only through INDIRECT_CALLS
below: an indirect call in a reachable function that the table does not cover
is an error, so a new function pointer or virtual call cannot escape the bound.

Roots (roots()): the start-up (Reset_Handler and everything it calls, mcu_main
included) and the tick interrupt, the latter on top of the frames it preempts
(Reset_Handler, mcu_main: interrupts are enabled in mcu_main's idle loop) and
the exception frame the core stacks. Recursion (a cycle in the reachable
graph) and unbounded dynamic frames make a root's figure no bound: reported,
and an error.

--json writes the figures (default MCU_BUILD/stack_usage.json); --check reads
budget.json's painted high-water marks and exits 1 when a static bound is
below its measurement (the analysis missed a frame or an edge) or a root does
not fit the stack the linker script reserves (_stack_top - _stack_bottom).
Exit 1 on any error of the analysis too."""
import argparse
import bisect
import json
import pathlib
import re
import subprocess
import sys

OBJDUMP = "arm-none-eabi-objdump"
NM = "arm-none-eabi-nm"

# The exception frame a Cortex-M7 stacks on entry to an interrupt. The images
# leave FPCCR at its reset value (ASPEN = 1, LSPEN = 1: automatic, lazy FP state
# preservation) and the interrupted thread has run floating-point code (the
# controller's assembly, the clock calibration), so CONTROL.FPCA is set and the
# core reserves the extended frame: r0-r3, r12, lr, pc, xPSR (8 words) + s0-s15,
# FPSCR and a reserved word (18 words) = 26 words. Lazy stacking defers the
# writes of the FP words, not the space. CCR.STKALIGN (fixed to 1 on the M7)
# may add one padding word to align the frame to 8 bytes.
BASIC_FRAME_BYTES = 8 * 4
EXTENDED_FRAME_BYTES = 26 * 4
ALIGNMENT_PAD_BYTES = 4
EXCEPTION_FRAME_BYTES = EXTENDED_FRAME_BYTES + ALIGNMENT_PAD_BYTES

# The tick interrupt's handler per board (board/<board>/board.cpp): CMSDK timer 0 on the
# mps2-an500, TIM6 on the NUCLEO-H743ZI. In robotenis-fw it is the only interrupt enabled.
TICK_HANDLERS = {"mps2-an500": "Timer0_Handler", "nucleo-h743zi": "Tim6Dac_Handler"}


def roots(board):
    """name -> (entry function, functions already on the stack when it runs, exception?).
    robotenis-fw enables interrupts in mcu_main (called by Reset_Handler) just before its
    WFI loop, and the tick stops before mcu_main goes on to its report: the tick preempts
    those two frames only."""
    return {
        "startup": ("Reset_Handler", [], False),
        "tick": (TICK_HANDLERS[board], ["Reset_Handler", "mcu_main()"], True),
    }

# The indirect calls of the images, resolved from the code: (caller, sites, callees).
# caller: a regular expression searched in the demangled name of the function that
# holds the calls; sites: how many indirect calls (blx rN, bx rN) each such function
# holds, exactly; callees: what they may call, regular expressions matched against the
# image's demangled function names ("@init_array": every entry of .preinit_array and
# .init_array). Per function, not per call site: its calls get the union of the callees.
# The count makes a new indirect call in a function already here fail as surely as one
# elsewhere (the compiler's inlining can change it too: then look at what the new site
# calls before changing the count). Every callee pattern must find a function in the
# image, so a renamed one fails instead of resolving to nothing.
MOTION_PATH_OVERRIDES = (r"^robotenis::(Motion|PassThroughMotion|TargetPlan)::"
                         r"(duration_s|segment_count|piece_count|piece_start_s|segment_of_piece|piece_at|eval|"
                         r"start_point|end_point)\(")
# Controller::add_tasks's eight lambdas (captureless, so each is a plain _FUN), numbered
# in source order: #1 is the read task's.
TASK_TRAMPOLINES = (r"^robotenis::Controller::add_tasks\(robotenis::Scheduler&\)::"
                    r"\{lambda\(void\*, robotenis::TickContext const&\)#\d+\}::_FUN\(")
TICK_HANDLER = r"^robotenis::mcu::\(anonymous namespace\)::on_tick\(\)$"
UART_BYTE_SINK = r"^robotenis::mcu::board_put_byte\(char\)$"
INDIRECT_CALLS = [
    # runtime.cpp's run_constructors (inlined): the static constructors the linker
    # collected, .preinit_array's loop and .init_array's.
    (r"^Reset_Handler$", 2, ["@init_array"]),
    # board.cpp: the tick handler given to board_tick_start (or to board_tick_on_trigger,
    # for PendSV); robotenis-fw's is fw_main.cpp's on_tick.
    (r"^(Timer0_Handler|Tim6Dac_Handler|PendSV_Handler)$", 1, [TICK_HANDLER]),
    # Scheduler::tick: the clock twice (Clock::DoNowNs, virtual; BoardClock on the boards)
    # and each slot's TaskFn: the trampolines Controller::add_tasks registers (lambdas
    # calling Controller::task_*). Scheduler's trampoline for Task objects (add_task(Task&))
    # is not linked: no Task exists in the images.
    (r"^robotenis::Scheduler::tick\(\)$", 3, [r"^robotenis::mcu::BoardClock::DoNowNs\(\) const$", TASK_TRAMPOLINES]),
    # The read trampoline, Controller::task_read inlined: DrivePort::DoRead (virtual), the
    # in-image drives (ModelDrives, the only DrivePort of robotenis-fw).
    (TASK_TRAMPOLINES.replace(r"#\d+", "#1"), 1, [r"^robotenis::mcu::ModelDrives::DoRead\("]),
    # Controller::task_write: DrivePort::DoWrite (virtual).
    (r"^robotenis::Controller::task_write\(", 1, [r"^robotenis::mcu::ModelDrives::DoWrite\("]),
    # MotionPath's virtual methods (its overrides in the image: the motion, a target plan):
    # the path checks, the reference generator and the sequencer fly either.
    (r"^robotenis::validate_path\(", 12, [MOTION_PATH_OVERRIDES]),
    (r"^robotenis::\(anonymous namespace\)::TorqueGrid::take\(", 3, [MOTION_PATH_OVERRIDES]),
    (r"^robotenis::ReferenceGenerator::fly\(", 4, [MOTION_PATH_OVERRIDES]),
    (r"^robotenis::ReferenceGenerator::path_at\(", 1, [MOTION_PATH_OVERRIDES]),
    (r"^robotenis::Sequencer::on_(holding|enabling|idle)\(", 1, [MOTION_PATH_OVERRIDES]),
    (r"^robotenis::Sequencer::on_motion\(", 3, [MOTION_PATH_OVERRIDES]),
    # console.cpp's put_char (inlined): the byte sink console_init was given, the board's UART.
    (r"^robotenis::mcu::(put|put_u64)\(", 1, [UART_BYTE_SINK]),
    (r"^robotenis::mcu::put_hex32\(", 2, [UART_BYTE_SINK]),
    (r"^robotenis::mcu::put_kv\(", 3, [UART_BYTE_SINK]),
    (r"^robotenis::mcu::put_task_stats\(", 6, [UART_BYTE_SINK]),
    # runtime.cpp: the application's fault action (set_fault_action); robotenis-fw's
    # stop_drives. No root reaches it (the fault handler ends the run).
    (r"^mcu_fault_report$", 1, [r"^robotenis::mcu::\(anonymous namespace\)::stop_drives\(\)$"]),
]


class AnalysisError(Exception):
    pass


def run(args):
    return subprocess.run(args, capture_output=True, text=True, check=True).stdout


def demangle(names):
    if not names:
        return []
    out = subprocess.run(["arm-none-eabi-c++filt"], input="\n".join(names) + "\n", capture_output=True, text=True,
                         check=True).stdout.splitlines()
    if len(out) != len(names):
        raise AnalysisError("c++filt: not one name per name")
    return out


# ---------------------------------------------------------------------------
# Names: a .su file says "void robotenis::mcu::{anonymous}::on_tick()", nm -C
# says "robotenis::mcu::(anonymous namespace)::on_tick()"; both are reduced to a
# key without return type, parameters and template arguments. Overloads and the
# lambdas of one function share a key: they get the largest of their frames.

OPERATORS = re.compile(r"operator\s*(\(\)|\[\]|<<=|>>=|<=>|<<|>>|<=|>=|->\*|->|==|!=|&&|\|\||\+\+|--|[-+*/%^&|~!=<>,]=?)")
GROUP = re.compile(r"\([^(){}<>]*\)|<[^(){}<>]*>|\{[^(){}<>]*\}")


def arity(name):
    """The function's own (last, outermost) parameter list, each parameter reduced to its
    type's last identifier ("robotenis::DeltaKinematics const&" -> "DeltaKinematics"), as
    a tuple; None when the name ends in something else (GCC's <lambda(...)> for a lambda's
    operator()). A typedef (Vec3 in the .su, Eigen::Matrix in the symbol) makes two lists
    of one function differ: matching then falls back to the number of parameters."""
    s = re.sub(r"\s*\[(with|clone) .*\]$", "", name).strip()
    s = re.sub(r"(\s+(const|volatile|noexcept)|\s*&&?)+$", "", s)
    if not s.endswith(")"):
        return None
    depth, start = 0, None
    for i in range(len(s) - 1, -1, -1):
        c = s[i]
        if c in ")>}]":
            depth += 1
        elif c in "(<{[":
            depth -= 1
            if depth == 0:
                start = i
                break
    if start is None:
        return None
    inner, depth, params, cur = s[start + 1:-1].strip(), 0, [], ""
    if inner in ("", "void"):
        return ()
    for c in inner + ",":
        if c == "," and depth == 0:
            params.append(cur)
            cur = ""
            continue
        depth += c in "(<{["
        depth -= c in ")>}]"
        if depth == 0 and c not in ">)}]":
            cur += c
    ids = []
    for p in params:
        words = [w for w in re.findall(r"[A-Za-z_]\w*", p) if w not in ("const", "volatile", "unsigned", "signed")]
        ids.append(words[-1] if words else p.strip())
    return tuple(ids)


def name_key(name):
    s = re.sub(r"\s*\[with .*\]$", "", name)  # a template's arguments, .su side
    s = re.sub(r"\s*\[clone [^\]]*\]", "", s)
    s = s.replace("(anonymous namespace)", "ANON").replace("{anonymous}", "ANON")
    s = OPERATORS.sub(lambda m: "operator_" + "".join(f"{ord(c):x}" for c in m[1]), s)
    s = re.sub(r"<lambda\(", "<LAMBDA(", s)
    s = re.sub(r"\{lambda\(", "{LAMBDA(", s)
    prev = None
    while prev != s:
        prev = s
        # a lambda's group becomes a name of its own, the others vanish
        s = GROUP.sub(lambda m: "LAMBDA" if m[0][1:].startswith("LAMBDA") else "", s)
    s = re.sub(r"(\s+(const|volatile|noexcept)|\s*&&?)+$", "", s.strip())
    key = s.split()[-1] if s.split() else s
    # GCC names a lambda's operator() by the lambda alone
    if key.endswith("LAMBDA"):
        key += "::operator_2829"
    return key


# ---------------------------------------------------------------------------
# The objects of the image: the link map's LOAD lines (objects) and archive
# members, resolved to their .su files beside the objects.

def linked_objects(map_path, link_dir):
    text = map_path.read_text()
    objects, members = [], set()
    for m in re.finditer(r"^LOAD (\S+\.obj)$", text, re.M):
        objects.append((link_dir / m[1]).resolve())
    for m in re.finditer(r"^(\S+\.a)\((\S+?\.obj)\)$", text, re.M):
        members.add(((link_dir / m[1]).resolve(), m[2]))
    for archive, member in sorted(members):
        found = list((archive.parent / "CMakeFiles" / (archive.stem[3:] + ".dir")).rglob(member))
        if len(found) != 1:
            raise AnalysisError(f"{archive.name}({member}): {len(found)} objects found for it")
        objects.append(found[0])
    return objects


UNNAMED = "?unnamed"


def match_su(by_key, dname):
    """The .su entry of a function of the object: by key; else by its last name alone when
    that is unique (an extern "C" function declared in a namespace: the .su names the
    namespace, the symbol does not); else the largest unnamed entry (an upper bound)."""
    key, params = name_key(dname), arity(dname)
    if (key, params) in by_key:
        return by_key[(key, params)], "su"
    if params is not None:
        # the overload whose parameter types agree in most places, when one does
        scored = sorted(((sum(a == b for a, b in zip(params, p)), size, kind)
                         for p, size, kind in by_key.get(("all", key), []) if p is not None and len(p) == len(params)),
                        reverse=True)
        if scored and scored[0][0] > 0 and (len(scored) == 1 or scored[1][0] < scored[0][0]):
            return (scored[0][1], scored[0][2]), "su (overload by its parameter types)"
    if params is not None and (key, len(params)) in by_key:
        return by_key[(key, len(params))], "su (largest of its overloads with as many parameters)"
    if key in by_key:
        return by_key[key], "su" if params is None else "su (largest of its overloads)"
    last = key.split("::")[-1]
    same = [k for k in by_key if isinstance(k, str) and k != UNNAMED and k.split("::")[-1] == last]
    if len(same) == 1:
        return by_key[same[0]], "su"
    if UNNAMED in by_key:
        return by_key[UNNAMED], "su (unnamed entry)"
    return None, None


def read_su(obj):
    su = obj.with_suffix(".su")
    if not su.exists():
        raise AnalysisError(f"{su}: missing (the objects must be compiled with -fstack-usage)")
    frames = {}
    for line in su.read_text().splitlines():
        m = re.match(r"^(.*?):\d+:\d+:(.*)\t(\d+)\t(\S+)$", line)
        if not m:
            continue
        # GCC 12 writes some names as ")" or "cpp)" (variadic functions, a file's static
        # initialisers): kept apart, for the functions no name matches
        key = name_key(m[2]) if "(" in m[2] else UNNAMED
        size, kind = int(m[3]), m[4]
        # by name, and by name and number of parameters (overloads apart)
        params = arity(m[2])
        frames.setdefault(("all", key), []).append((params, size, kind))
        for k in (key, (key, params), (key, None if params is None else len(params))):
            old = frames.get(k)
            if old is None or size > old[0]:
                frames[k] = (size, kind if old is None or old[1] == "static" else old[1])
            elif kind != "static":
                frames[k] = (old[0], kind)
    return frames


def su_frames(objects):
    """mangled symbol -> (bytes, qualifier, object) for every function of the project's objects."""
    frames = {}
    unmatched = []
    for obj in objects:
        by_key = read_su(obj)
        syms = [line.split(" ")[0] for line in run([NM, "--defined-only", "-f", "posix", str(obj)]).splitlines()
                if line.split(" ")[1] in "tTW"]
        for sym, dname in zip(syms, demangle(syms)):
            hit, how = match_su(by_key, dname)
            if hit is None:
                unmatched.append(f"{obj.name}: {dname}")
                continue
            old = frames.get(sym)
            if old is None or hit[0] > old[0]:
                frames[sym] = (hit[0], hit[1], how)
    return frames, unmatched


# ---------------------------------------------------------------------------
# The ELF: function symbols, the disassembly, each function's calls and its
# frame as the disassembly shows it.

FUNC_LABEL = re.compile(r"^([0-9a-f]+) <(.+)>:$")
INSN = re.compile(r"^\s*([0-9a-f]+):\t(\S+)(?:\t(.*))?$")
BRANCH = re.compile(r"^(b|bl|blx|b\.w|b\.n|b(eq|ne|cs|hs|cc|lo|mi|pl|vs|vc|hi|ls|ge|lt|gt|le)(\.w|\.n)?|cbn?z)$")


def reglist_bytes(operands):
    m = re.search(r"\{([^}]*)\}", operands)
    if not m:
        return 0
    total = 0
    for part in m[1].split(","):
        part = part.strip()
        r = re.match(r"^([rsd])(\d+)-[rsd](\d+)$", part)
        width = {"r": 4, "s": 4, "d": 8}
        if r:
            total += (int(r[3]) - int(r[2]) + 1) * width[r[1]]
        elif part:
            total += width.get(part[0], 4) if part[0] in "sd" and part[1:].isdigit() else 4
    return total


def stack_decrement(mnemonic, operands):
    """Bytes an instruction takes from the stack; None when it moves sp by a register."""
    ops = operands or ""
    if mnemonic in ("push", "push.w", "vpush", "vpush.64", "vpush.32"):
        return reglist_bytes(ops)
    if re.match(r"^(stmdb|stmfd|vstmdb)(\.w)?$", mnemonic) and ops.startswith("sp!"):
        return reglist_bytes(ops)
    if re.match(r"^(sub|subs|sub\.w|subw)$", mnemonic):
        m = re.match(r"^sp,\s*(?:sp,\s*)?#(\d+)", ops)
        if m:
            return int(m[1])
        if re.match(r"^sp,\s*(sp,\s*)?r\d+", ops):
            return None
    if re.match(r"^(str|str\.w|strd|vstr)$", mnemonic):
        m = re.search(r"\[sp,\s*#-(\d+)\]!", ops)
        if m:
            return int(m[1])
    return 0


def disassemble(elf):
    funcs = {}  # name -> {"addr", "direct": set, "indirect": [addr...], "frame": int, "dynamic": bool}
    starts = {}
    cur = None
    for line in run([OBJDUMP, "-d", "--no-show-raw-insn", str(elf)]).splitlines():
        m = FUNC_LABEL.match(line)
        if m:
            cur = funcs.setdefault(m[2], {"addr": int(m[1], 16), "direct": set(), "targets": set(), "indirect": [],
                                          "frame": 0, "dynamic": False})
            starts[int(m[1], 16)] = m[2]
            continue
        m = INSN.match(line)
        if not m or cur is None:
            continue
        addr, mnem, ops = int(m[1], 16), m[2], m[3] or ""
        dec = stack_decrement(mnem, ops)
        if dec is None:
            cur["dynamic"] = True
        else:
            cur["frame"] += dec
        if mnem in ("blx", "bx") and re.match(r"^r\d+$", ops.strip()) or \
                (mnem in ("mov", "mov.w") and ops.startswith("pc,")) or \
                (re.match(r"^ldr(\.w)?$", mnem) and ops.startswith("pc,") and not ops.startswith("pc, [sp], #4")):
            cur["indirect"].append(addr)
        elif BRANCH.match(mnem):
            # objdump names a target by the nearest symbol, which need not be the
            # function (an absolute symbol such as STACK_SIZE can be nearer): the address
            # decides, below
            t = re.match(r"^(?:r\d+,\s*)?([0-9a-f]+) <", ops)
            if t:
                cur["targets"].add(int(t[1], 16))
        # bx lr, pop {.., pc} and ldr pc, [sp], #4 return; tbb/tbh branch inside the function
    # A branch to another function is a call (bl) or a tail call (b.w); one into the
    # middle of another function (libgcc's conversions share the tail of __adddf3)
    # counts as a call of that function. A branch inside the function is its own flow.
    ordered = sorted((f["addr"], n) for n, f in funcs.items())
    addrs = [a for a, _ in ordered]
    for name, f in funcs.items():
        for target in f.pop("targets"):
            i = bisect.bisect_right(addrs, target) - 1
            if i >= 0 and ordered[i][1] != name:
                f["direct"].add(ordered[i][1])
    return funcs


def init_array_targets(elf, demangled_of):
    targets = []
    for section in (".preinit_array", ".init_array"):
        try:
            dump = run([OBJDUMP, "-s", "-j", section, str(elf)])
        except subprocess.CalledProcessError:
            continue
        for line in dump.splitlines():
            m = re.match(r"^\s[0-9a-f]+ ((?:[0-9a-f]{8} ?)+)", line)
            if not m:
                continue
            for word in m[1].split():
                targets.append(int.from_bytes(bytes.fromhex(word), "little") & ~1)
    return targets


# ---------------------------------------------------------------------------

def analyse(tree, board, image="robotenis-fw", image_dir=None):
    tree = pathlib.Path(tree).resolve()
    image_dir = pathlib.Path(image_dir) if image_dir else tree / board
    elf = image_dir / f"{image}.elf"
    objects = linked_objects(image_dir / f"{image}.map", tree / "board" / board)
    frames, unmatched = su_frames(objects)
    funcs = disassemble(elf)

    dem = dict(zip(funcs, demangle(list(funcs))))
    by_addr = {f["addr"]: n for n, f in funcs.items()}

    symbols = {}
    for line in run([NM, str(elf)]).splitlines():
        parts = line.split()
        if len(parts) == 3:
            symbols[parts[2]] = int(parts[0], 16)
    stack_size = symbols["_stack_top"] - symbols["_stack_bottom"]

    # indirect edges from the table
    table = [(re.compile(c), sites, callees) for c, sites, callees in INDIRECT_CALLS]

    def resolve(callee_patterns):
        out = set()
        for pat in callee_patterns:
            if pat == "@init_array":
                found = {by_addr[a] for a in init_array_targets(elf, dem) if a in by_addr}
            else:
                rx = re.compile(pat)
                found = {n for n in funcs if rx.search(dem[n])}
            if not found:
                raise AnalysisError(f"indirect-call table: '{pat}' matches no function of {elf.name}")
            out |= found
        return out

    def callees(name):
        f = funcs[name]
        out = {c for c in f["direct"] if c in funcs}
        if f["indirect"]:
            entries = [(sites, callees_) for rx, sites, callees_ in table if rx.search(dem[name])]
            where = ", ".join(f"{a:#x}" for a in f["indirect"])
            if not entries:
                raise AnalysisError(f"indirect call in {dem[name]} at {where}: not in tools/mcu/stack_usage.py's "
                                    f"INDIRECT_CALLS; add what it may call")
            if len(entries) > 1 or entries[0][0] != len(f["indirect"]):
                raise AnalysisError(f"{dem[name]}: {len(f['indirect'])} indirect calls (at {where}), INDIRECT_CALLS "
                                    f"expects {', '.join(str(e[0]) for e in entries)}: see what the new one calls")
            out |= resolve(entries[0][1])
        return out

    def frame(name):
        hit = frames.get(name)
        f = funcs[name]
        # GCC's .su leaves out what a variadic function's prologue pushes of its
        # arguments (measured: with_context, 280 B in the .su, 288 B pushed):
        # the larger of the two counts
        if hit is not None and (f["frame"] <= hit[0] or f["dynamic"]):
            return hit[0], hit[1], hit[2]
        if hit is not None:
            return f["frame"], hit[1], "disassembly (above the .su's)"
        return f["frame"], "dynamic" if f["dynamic"] else "static", "disassembly"

    cross_check = []
    for name, hit in frames.items():
        if name in funcs and funcs[name]["frame"] > hit[0] and not funcs[name]["dynamic"]:
            cross_check.append({"function": dem[name], "su_bytes": hit[0], "disassembly_bytes": funcs[name]["frame"]})

    by_demangled = {}
    for n in funcs:
        by_demangled.setdefault(dem[n], n)
        by_demangled.setdefault(n, n)

    results, errors = {}, []
    for root, (entry, preempted, exception) in roots(board).items():
        memo, on_path = {}, []

        def worst(name):
            if name in memo:
                return memo[name]
            if name in on_path:
                cycle = on_path[on_path.index(name):] + [name]
                raise AnalysisError("recursion: " + " -> ".join(dem[c] for c in cycle))
            on_path.append(name)
            size, kind, source = frame(name)
            best, best_path = 0, []
            for c in sorted(callees(name)):
                total, path = worst(c)
                if total > best:
                    best, best_path = total, path
            on_path.pop()
            step = {"function": dem[name], "frame_bytes": size, "kind": kind, "frame_from": source}
            memo[name] = (size + best, [step] + best_path)
            return memo[name]

        try:
            if entry not in by_demangled:
                raise AnalysisError(f"root {root}: {entry} not in {elf.name}")
            total, path = worst(by_demangled[entry])
            below = []
            for p in preempted:
                if p not in by_demangled:
                    raise AnalysisError(f"root {root}: {p} not in {elf.name}")
                size, kind, source = frame(by_demangled[p])
                below.append({"function": p, "frame_bytes": size, "kind": kind, "frame_from": source})
            exc = EXCEPTION_FRAME_BYTES if exception else 0
            # any reachable one, not only the worst path's: its size is unknown
            dynamic = sorted({dem[n] for n in memo if frame(n)[1] == "dynamic"} |
                             {s["function"] for s in below if s["kind"] == "dynamic"})
            if dynamic:
                errors.append(f"root {root}: unbounded dynamic frames: {', '.join(dynamic)}")
            results[root] = {
                "entry": entry,
                "bytes": sum(s["frame_bytes"] for s in below) + exc + total,
                "preempted": below,
                "exception_frame_bytes": exc,
                "path": path,
                "functions_reached": len(memo),
                "dynamic_bounded": sorted({dem[n] for n in memo if frame(n)[1] == "dynamic,bounded"}),
            }
        except AnalysisError as e:
            errors.append(str(e))
    lib_frames = sorted({s["function"] for r in results.values() for s in r["path"]
                         if s["frame_from"].startswith("disassembly")})
    return {
        "image": str(elf),
        "stack_size_bytes": stack_size,
        "exception_frame": f"{EXTENDED_FRAME_BYTES} B extended frame (26 words: FPCCR.ASPEN=LSPEN=1 at reset "
                           f"values, FPCA set) + {ALIGNMENT_PAD_BYTES} B alignment; {BASIC_FRAME_BYTES} B without FP context",
        "roots": results,
        "frames_from_disassembly_on_paths": lib_frames,
        "su_unmatched_symbols": unmatched,
        "su_below_disassembly": cross_check,
        "errors": list(dict.fromkeys(errors)),  # the same error once, whichever roots met it
    }


def analyse_image(build, board="mps2-an500", image="robotenis-fw"):
    """analyse() with tools/mcu/build.sh's layout: the QEMU board's tree is MCU_BUILD
    itself, another board's MCU_BUILD/tree-<board>; the images in MCU_BUILD/<board>."""
    build = pathlib.Path(build).resolve()
    tree = build if board == "mps2-an500" else build / f"tree-{board}"
    return analyse(tree, board, image, image_dir=build / board)


def check(result, budget):
    """The static bounds against the painted marks and the reserved stack."""
    failures = []
    roots = result["roots"]
    size = result["stack_size_bytes"]
    for root, r in roots.items():
        if r["bytes"] > size:
            failures.append(f"{root}: worst path {r['bytes']} B does not fit the {size} B stack")
    marks = {"startup": budget.get("setup_stack_high_water_bytes"),
             "tick": budget.get("tick_stack_high_water_bytes")}
    for root, mark in marks.items():
        if root in roots and mark:
            if roots[root]["bytes"] < mark:
                failures.append(f"{root}: static worst path {roots[root]['bytes']} B below the painted "
                                f"high-water mark {mark} B: a frame or a call is missing")
    whole = budget.get("stack_high_water_bytes")
    if whole and roots and max(r["bytes"] for r in roots.values()) < whole:
        failures.append(f"whole run: static worst path below the painted high-water mark {whole} B")
    return failures


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mcu_build")
    ap.add_argument("board", nargs="?", default="mps2-an500")
    ap.add_argument("--image", default="robotenis-fw")
    ap.add_argument("--json")
    ap.add_argument("--check", metavar="BUDGET_JSON")
    args = ap.parse_args()
    build = pathlib.Path(args.mcu_build).resolve()
    try:
        result = analyse_image(build, args.board, args.image)
    except (AnalysisError, subprocess.CalledProcessError, OSError) as e:
        print(f"stack_usage: {e}", file=sys.stderr)
        return 1
    out = pathlib.Path(args.json) if args.json else build / "stack_usage.json"
    out.write_text(json.dumps(result, indent=2) + "\n")
    for root, r in result["roots"].items():
        extra = " + ".join(f"{p['function']} {p['frame_bytes']}" for p in r["preempted"])
        if r["exception_frame_bytes"]:
            extra += f" + exception frame {r['exception_frame_bytes']}"
        print(f"stack_usage: {root}: {r['bytes']} B of {result['stack_size_bytes']} B"
              + (f" ({extra} + the path)" if extra else ""))
        for s in r["path"]:
            print(f"  {s['frame_bytes']:6d} {s['kind']:8s} {s['function']}")
    for e in result["errors"]:
        print(f"stack_usage: error: {e}", file=sys.stderr)
    failures = list(result["errors"])
    if args.check:
        budget = json.loads(pathlib.Path(args.check).read_text())
        for f in check(result, budget):
            print(f"stack_usage: FAIL {f}", file=sys.stderr)
            failures.append(f)
    print(f"stack_usage: -> {out}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
