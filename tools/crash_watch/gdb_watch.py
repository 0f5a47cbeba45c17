"""gdb: when the marked test starts, every JIT kernel with loops already in memory (anonymous
executable mappings of >= 2 KiB: by then Dr.Jit reuses the tests' kernels, compiled for the
same IR in earlier tests) gets a breakpoint after its prologue; there,
hardware watchpoints go on the frame's saved rbx and return-address slots (per thread). A write
to them from that kernel's code (same rbp) is the overrun: the run stops and the registers and
the code around the writing instruction are logged."""
import gdb, os
gdb.execute("set pagination off")
log = open(os.environ.get("CRASH18_EVENTS", "/tmp/stress/crash_watch_events.txt"), "w")
PROLOGUE = bytes.fromhex("554889e54157415641554154 53".replace(" ", ""))
state = {"armed": False, "regions": [], "entries": [], "watch": {}, "seen": set()}

def in_jit(pc):
    return any(lo <= pc < hi for lo, hi in state["regions"])

class Watch(gdb.Breakpoint):
    def __init__(self, addr, what, rbp):
        super().__init__(f"*(long*){addr:#x}", type=gdb.BP_WATCHPOINT, internal=True)
        self.what, self.rbp = what, rbp
    def stop(self):
        pc = int(gdb.parse_and_eval("$pc"))
        if not in_jit(pc) or int(gdb.parse_and_eval("$rbp")) != self.rbp:
            return False
        inf = gdb.selected_inferior()
        if bytes(inf.read_memory(pc, 1))[0] == 0x55 or bytes(inf.read_memory(pc - 1, 1))[0] == 0x53:
            return False                          # the call into the kernel, its push %rbx
        log.write(f"HIT {self.what} pc={pc:#x} thread={gdb.selected_thread().num}\n")
        log.write(gdb.execute("info all-registers", to_string=True))
        log.write(gdb.execute(f"x/400i {pc - 1200}", to_string=True))
        log.flush()
        return True

class Entry(gdb.Breakpoint):
    def __init__(self, addr):
        super().__init__(f"*{addr:#x}", internal=True)
    def stop(self):
        th = gdb.selected_thread().num
        rbp = int(gdb.parse_and_eval("$rbp"))
        if th in state["watch"] and state["watch"][th][0].rbp == rbp:
            return False                             # same frame: its watchpoints stand
        for w in state["watch"].pop(th, []):
            w.delete()
        if len(state["watch"]) >= 2:         # 4 debug registers: 2 threads
            return False
        state["watch"][th] = [Watch(rbp + 8, f"ret slot thread {th}", rbp),
                              Watch(rbp - 0x28, f"rbx slot thread {th}", rbp)]
        return False

def scan(lo, hi):
    """Entry breakpoints on the kernel prologues in [lo, hi)."""
    code = bytes(gdb.selected_inferior().read_memory(lo, hi - lo))
    state["regions"].append((lo, hi))
    n, i = 0, code.find(PROLOGUE)
    while i >= 0:
        addr = lo + i + len(PROLOGUE)
        if addr not in state["seen"]:
            state["seen"].add(addr)
            state["entries"].append(Entry(addr))
            n += 1
        i = code.find(PROLOGUE, i + 1)
    return n


def scan_existing():
    n = 0
    for line in open(f"/proc/{gdb.selected_inferior().pid}/maps"):
        f = line.split()
        if len(f) == 5 and f[1].startswith("r-x"):          # anonymous, executable
            lo, hi = (int(a, 16) for a in f[0].split("-"))
            if hi - lo >= 0x800:                             # kernels with loops, not copies
                n += scan(lo, hi)
    log.write(f"kernels already in memory: {n} entries\n"); log.flush()


class Mark(gdb.Breakpoint):
    def stop(self):
        rdi = int(gdb.parse_and_eval("$rdi"))
        if rdi == 1818:
            state["armed"] = True
            scan_existing()
            log.write("armed\n"); log.flush()
        elif rdi == 1819:
            state["armed"] = False
            for b in state["entries"]:
                b.delete()
            for ws in state["watch"].values():
                for w in ws:
                    w.delete()
            state.update(entries=[], watch={}, seen=set())
            log.write("disarmed\n"); log.flush()
        return False

gdb.execute("set breakpoint pending on")
Mark("getpgid")
