"""Cross builds of a generated model for the Cortex-M targets, and the host twin that checks them.

`cross_build` generates the model at the target's precision, compiles the generated C and the
hand-written MCU programs (firmware_sim/mcu/mcu_*.c, with the runtime of firmware_sim/runtime/) with arm-none-eabi-gcc and newlib, links them
for QEMU's mps2 boards and checks what a firmware must not have:

* warnings: firmware_sim/flags.mk's, every build's (`-std=c99 -Wall -Wextra -Werror -pedantic
  -Wmissing-prototypes -Wdouble-promotion -Wfloat-conversion`; the generated C also
  `-Wno-unused-parameter`: CasADi's functions take iw, w and mem whether they use them or not).
  `-std=c99`, not gnu99, also keeps GCC from fusing a*b+c into one FMA (ISO C's default
  -ffp-contract=off): fused, the results would differ from the host's in the last bits;
* the generated objects hold no .data or .bss (no mutable static state) and need nothing but
  the maths functions of their precision;
* the link map: every archive member comes from libm, or from libc/libgcc to satisfy libm
  (errno) or the programs' <string.h> calls (memcpy, memset, strcmp, strlen). The firmware
  example is checked too: its report is stdio only where the host build asks for it
  (-DPCVCC_EXAMPLE_STDIO), never on a board.

The generated C is compiled with the target's optimisation (firmware_sim/flags.mk's
PCVCC_OPT_CORTEX_*: the same values, fewer instructions per call).

Programs (ELF): `steps` (the step on recorded states, counted), `steps_trace` (the same, the
maths library's results recorded: mcu_libm_trace.c), `loop` (the whole task closed loop: the
step at the target's precision, the plant and the true path in double: mcu_loop.c). The host
twin `host_steps` runs the same program on x86-64 with the target's maths results replayed
(mcu_libm_replay.c), for the bit-for-bit comparison.
"""

from __future__ import annotations

import os
import re
import shutil
from dataclasses import dataclass
from pathlib import Path

from pcvcc.codegen import flags
from pcvcc.codegen.build import STAMP, default_build_dir, files_in, firmware_inputs, input_digest, locked, stamp_is
from pcvcc.codegen.generate import generate
from pcvcc.config.schema import Config
from pcvcc.errors import BuildError
from pcvcc.files import write_text
from pcvcc.locations import firmware_dir
from pcvcc.tools import run_tool

TOOLCHAIN_PACKAGES = ("gcc-arm-none-eabi", "libnewlib-arm-none-eabi", "qemu-system-arm")
WARNINGS = flags.warnings()          # firmware_sim/flags.mk: every build's
OPT = flags.optimisation()
# per-function sections: code size per function, and --gc-sections drops what a program does not call
SECTIONS = ("-ffunction-sections", "-fdata-sections")
GENERATED_EXTRA = flags.generated_extra()
# fmod: the periodic (soak) path and the criterion's cycle; floor: the parameter check's whole numbers
LIBM = {"double": {"sin", "cos", "exp", "expm1", "sqrt", "fmod", "floor"},
        "float": {"sinf", "cosf", "expf", "expm1f", "sqrtf", "fmodf", "floorf"}}
STRING_FUNCTIONS = {"memcpy", "memset", "memmove", "strchr", "strcmp", "strlen"}
TRACED = ("sin", "cos", "exp", "expm1", "sinf", "cosf", "expf", "expm1f")


@dataclass(frozen=True)
class Target:
    """One Cortex-M target.

    Attributes:
        name: "cortex-m7" or "cortex-m4f".
        precision: the controller's precision there.
        cpu_flags: GCC's -mcpu/-mfpu/-mfloat-abi/-mthumb.
        machine: QEMU's board.
        fpu: the FPU, in words.
        clock_hz: the clock the time estimate is quoted at (a typical part) [Hz].
        cpi: (low, high) cycles per instruction assumed for the estimate.
        cpi_note: where the CPI assumption comes from.
    """

    name: str
    precision: str
    cpu_flags: tuple[str, ...]
    machine: str
    fpu: str
    clock_hz: float
    cpi: tuple[float, float]
    cpi_note: str


TARGETS = {
    "cortex-m7": Target("cortex-m7", "double", ("-mcpu=cortex-m7", "-mfpu=fpv5-d16", "-mfloat-abi=hard", "-mthumb"),
                        "mps2-an500", "FPv5 double precision (fpv5-d16), hard float", 480e6, (1.0, 2.0),
                        "dual-issue core: about 1 for straight-line FPU code, up to 2 with the divisions, "
                        "loads from flash and the library calls' branches"),
    "cortex-m4f": Target("cortex-m4f", "float", ("-mcpu=cortex-m4", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard", "-mthumb"),
                         "mps2-an386", "FPv4 single precision (fpv4-sp-d16), hard float", 168e6, (1.2, 2.0),
                         "single-issue core: 1 per ALU/FPU op, 2 per load/store pair, 14 per VDIV.F32 "
                         "and VSQRT.F32"),
}


@dataclass(frozen=True)
class CrossBuild:
    """What a cross build produced and checked.

    Attributes:
        target: the target.
        name: the model (e.g. "sim_f32").
        gen_dir: its generated folder.
        build_dir: where the objects and programs are.
        programs: ELF by program ("steps", "steps_trace", "loop").
        functions: per generated function of the controller: text bytes and stack bytes
            (-fstack-usage), "reachable" from the tracking step.
        step: the tracking step's C name.
        checks: what was checked, in words.
        rebuilt: whether anything was compiled.
    """

    target: Target
    name: str
    gen_dir: Path
    build_dir: Path
    programs: dict[str, Path]
    functions: dict[str, dict]
    step: str
    checks: tuple[str, ...]
    rebuilt: bool

    @property
    def step_text_bytes(self) -> int:
        """Code of the tracking step: its function and every generated function it calls [bytes]."""
        return sum(f["text_bytes"] for f in self.functions.values() if f["reachable"])

    @property
    def step_stack_bytes(self) -> int:
        """Static stack of the tracking step's deepest chain of generated calls (-fstack-usage) [bytes]."""
        return max(f["chain_stack_bytes"] for f in self.functions.values() if f["reachable"])


def missing_toolchain() -> str | None:
    """None when arm-none-eabi-gcc, newlib and qemu-system-arm are there, else one line naming
    the Debian packages to install."""
    gcc = shutil.which("arm-none-eabi-gcc")
    missing = []
    if gcc is None:
        missing.append("arm-none-eabi-gcc")
    elif not _newlib_present(gcc):
        missing.append("newlib")
    if shutil.which("qemu-system-arm") is None:
        missing.append("qemu-system-arm")
    if not missing:
        return None
    return (f"{', '.join(missing)} not found: install the Debian packages {' '.join(TOOLCHAIN_PACKAGES)} "
            f"(apt-get install {' '.join(TOOLCHAIN_PACKAGES)})")


def _newlib_present(gcc: str) -> bool:
    done = run_tool([gcc, "-print-file-name=libm.a"], "arm-none-eabi-gcc")
    return Path(done.stdout.strip()).is_file()


def default_cross_root() -> Path:
    """build/mcu/ in the checkout (or under the current directory outside one)."""
    return default_build_dir("mcu")


def _tool(name: str) -> str:
    path = shutil.which(name)
    if path is None:
        raise BuildError(missing_toolchain() or f"{name} not found", value=name)
    return path


def _compile(cc: str, flags: list[str], src: Path, obj: Path, includes: list[Path]) -> None:
    cmd = [cc, *flags, *[f"-I{d}" for d in includes], "-c", str(src), "-o", str(obj)]
    run_tool(cmd, f"compiling {src.name} failed", error=BuildError)


def cross_build(config: Config, target: str, root: Path | str | None = None, *,
                fixed_geometry: bool = False) -> CrossBuild:
    """Generate `config` at `target`'s precision and build its MCU programs, checked.

    Args:
        config: the robot config (any precision: the target's is used).
        target: a key of TARGETS.
        root: folder of the generated models and builds (default: build/mcu/).
        fixed_geometry: build the fixed-geometry model (codegen/generate.py: the robot's entries
            of p folded into the step), into <root>/<target>-fixed/; the closed loop's world is
            the generic double model's, as for the generic build.

    Raises:
        BuildError: an unknown target, a missing toolchain, a failed compile or link, or a broken
            firmware rule (named).
    """
    if target not in TARGETS:
        raise BuildError(f"unknown target {target!r}", value=target, allowed=tuple(TARGETS))
    tgt = TARGETS[target]
    reason = missing_toolchain()
    if reason:
        raise BuildError(reason)
    root = Path(root).resolve() if root is not None else default_cross_root()
    model = config.at_precision(tgt.precision)
    world = config.at_precision("double")
    gen_root = root / "generated"
    report = generate(model, gen_root, fixed_geometry=fixed_geometry)
    name = report.out_dir.name
    world_report = generate(world, gen_root) if world.name != name else report
    build_dir = root / (f"{target}-fixed" if fixed_geometry else target)
    fw = firmware_dir()
    cc, host_cc = _tool("arm-none-eabi-gcc"), os.environ.get("CC", "cc")
    with locked(build_dir):
        # this file too: its flags and link steps are the build's recipe, as the Makefile is the host's
        inputs = files_in(report.out_dir, world_report.out_dir) + firmware_inputs(fw) + [Path(__file__)]
        digest = input_digest(inputs, [target, *tgt.cpu_flags, cc, host_cc, report.out_dir.name,
                                       world_report.out_dir.name])
        stamp = build_dir / STAMP
        rebuilt = not stamp_is(build_dir, digest)
        if rebuilt:
            stamp.unlink(missing_ok=True)
            _build_all(tgt, name, report.out_dir, world.name, world_report.out_dir, build_dir, fw, cc, host_cc)
            write_text(stamp, digest + "\n")
        checks = _check(tgt, name, build_dir)
        functions = _function_table(build_dir / "obj" / f"{name}_controller.o", report.step)
    programs = {p: build_dir / f"{p}.elf" for p in ("steps", "steps_trace", "loop", "example")}
    programs["host_steps"] = build_dir / "host_steps"
    return CrossBuild(target=tgt, name=name, gen_dir=report.out_dir, build_dir=build_dir, programs=programs,
                      functions=functions, step=report.step, checks=checks, rebuilt=rebuilt)


def _build_all(tgt: Target, name: str, gen: Path, world_name: str, world_gen: Path, build_dir: Path, fw: Path,
               cc: str, host_cc: str) -> None:
    obj = build_dir / "obj"
    world_obj = build_dir / "world"
    host = build_dir / "host"
    for d in (obj, world_obj, host):
        d.mkdir(parents=True, exist_ok=True)
    base = [*tgt.cpu_flags, *WARNINGS, *OPT, *SECTIONS]
    # the generated C with the target's own optimisation (firmware_sim/flags.mk says why); the
    # last -O wins over base's
    gen_flags = base + list(flags.target_optimisation(tgt.name)) + list(GENERATED_EXTRA) + ["-fstack-usage"]
    runtime, sim_world, mcu = fw / "runtime", fw / "world", fw / "mcu"
    for part in ("controller", "paths"):
        _compile(cc, gen_flags, gen / f"{name}_{part}.c", obj / f"{name}_{part}.o", [])
    hand = [runtime / "pcvcc_runtime.c", sim_world / "pcvcc_tasks.c", runtime / "example_firmware.c",
            *(mcu / f"{stem}.c" for stem in ("mcu_steps", "mcu_loop", "mcu_board_qemu", "mcu_libm_none",
                                             "mcu_libm_trace", "mcu_example"))]
    for src in hand:
        _compile(cc, base + ["-fstack-usage"], src, obj / f"{src.stem}.o", [gen, runtime, sim_world, mcu])
    # The simulated world of the closed loop, in double: the double model's plant, measurement
    # and paths behind mcu_world.h, linked into one object whose only global symbols are
    # mcu_world_*: its runtime copy (built against the double model) cannot clash with the
    # controller's.
    for part in ("plant", "paths"):  # not the firmware's: the build's common -O
        _compile(cc, base + list(GENERATED_EXTRA), world_gen / f"{world_name}_{part}.c",
                 world_obj / f"{world_name}_{part}.o", [])
    for src in (runtime / "pcvcc_runtime.c", sim_world / "pcvcc_tasks.c", sim_world / "pcvcc_world.c",
                mcu / "mcu_world.c"):
        _compile(cc, base, src, world_obj / f"{src.stem}.o", [world_gen, runtime, sim_world, mcu])
    ld, objcopy = _tool("arm-none-eabi-ld"), _tool("arm-none-eabi-objcopy")
    world = build_dir / "world.o"
    run_tool([ld, "-r", "-o", str(world), *sorted(str(p) for p in world_obj.glob("*.o"))], "linking the world",
             error=BuildError)
    keep = ["mcu_world_measure", "mcu_world_advance", "mcu_world_path", "mcu_world_start"]
    run_tool([objcopy, *[f"--keep-global-symbol={s}" for s in keep], str(world)], "localising the world",
             error=BuildError)

    link = [cc, *tgt.cpu_flags, "-nostartfiles", "-T", str(mcu / "mcu_cortexm.ld"), "-Wl,--gc-sections"]
    libs = ["-lm", "-lc", "-lgcc"]
    common = [str(obj / f"{name}_controller.o"), str(obj / "pcvcc_runtime.o"), str(obj / "mcu_board_qemu.o")]
    wrap = [f"-Wl,--wrap={f}" for f in TRACED]
    programs = {
        "steps": common + [str(obj / "mcu_steps.o"), str(obj / "mcu_libm_none.o")],
        "steps_trace": wrap + common + [str(obj / "mcu_steps.o"), str(obj / "mcu_libm_trace.o")],
        "loop": common + [str(obj / f"{name}_paths.o"), str(obj / "pcvcc_tasks.o"), str(obj / "mcu_loop.o"),
                          str(world)],
        # the firmware example (docs/your-firmware.md): the controller and the runtime, nothing of the simulation
        "example": common + [str(obj / "mcu_example.o"), str(obj / "example_firmware.o")],
    }
    for prog, parts in programs.items():
        elf = build_dir / f"{prog}.elf"
        run_tool(link + [f"-Wl,-Map={build_dir / prog}.map", *parts, *libs, "-o", str(elf)],
                 f"linking {prog} for {tgt.name} failed", error=BuildError)

    # the host twin: the same program and generated code, with the target's maths replayed
    host_flags = [*WARNINGS, *OPT]
    _compile(host_cc, host_flags + list(GENERATED_EXTRA), gen / f"{name}_controller.c", host / "controller.o", [])
    for src in (runtime / "pcvcc_runtime.c", mcu / "mcu_steps.c", mcu / "mcu_board_host.c"):
        _compile(host_cc, host_flags, src, host / f"{src.stem}.o", [gen, runtime, mcu])
    # the replay shim uses the host's C library (qsort, fopen): gnu99 for sincos's declaration
    _compile(host_cc, ["-std=gnu99", "-Wall", "-Wextra", "-Werror", *OPT], mcu / "mcu_libm_replay.c",
             host / "mcu_libm_replay.o", [mcu])
    run_tool([host_cc, *OPT, *wrap, "-Wl,--wrap=sincos", "-Wl,--wrap=sincosf", *sorted(str(p) for p in host.glob("*.o")),
              "-lm", "-o", str(build_dir / "host_steps")], "linking host_steps failed", error=BuildError)


def _sections(path: Path) -> list[tuple[str, int]]:
    done = run_tool([_tool("arm-none-eabi-size"), "-A", str(path)], "arm-none-eabi-size")
    out = []
    for line in done.stdout.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[0].startswith(".") and parts[1].isdigit():
            out.append((parts[0], int(parts[1])))
    return out


def _undefined(path: Path) -> set[str]:
    done = run_tool([_tool("arm-none-eabi-nm"), "-u", str(path)], "arm-none-eabi-nm")
    return {line.split()[-1] for line in done.stdout.splitlines() if line.strip()}


_MEMBER = re.compile(r"^(\S+)\((\S+)\)\s*$")


def _archive_members(map_file: Path) -> list[tuple[str, str, str, str]]:
    """(archive, member, needed by, symbol) from a GNU ld map's "Archive member included" list."""
    lines = map_file.read_text().splitlines()
    try:
        start = lines.index("Archive member included to satisfy reference by file (symbol)")
    except ValueError:
        return []
    out = []
    i = start + 2
    while i < len(lines) and lines[i].strip():
        head = _MEMBER.match(lines[i].strip())
        if head and i + 1 < len(lines):
            reason = lines[i + 1].strip()
            m = re.match(r"^(\S+) \((\S+)\)$", reason)
            if m:
                out.append((Path(head.group(1)).name, head.group(2), m.group(1), m.group(2)))
            i += 2
        else:
            i += 1
    return out


def _check(tgt: Target, name: str, build_dir: Path) -> tuple[str, ...]:
    """The firmware rules on the built objects and link maps (see the module docstring)."""
    problems, done = [], []
    allowed = LIBM[tgt.precision]
    for part in ("controller", "paths"):
        obj = build_dir / "obj" / f"{name}_{part}.o"
        state = [(s, n) for s, n in _sections(obj) if (s.startswith((".data", ".bss")) and n > 0)]
        if state:
            problems.append(f"{obj.name} has mutable static data: {state}")
        extra = _undefined(obj) - allowed
        if extra:
            problems.append(f"{obj.name} needs {sorted(extra)}, beyond {tgt.precision} libm {sorted(allowed)}")
    done.append(f"generated objects: no .data/.bss, undefined symbols within {sorted(allowed)}")
    for prog in ("steps", "steps_trace", "loop", "example"):
        members = _archive_members(build_dir / f"{prog}.map")
        for archive, member, needed_by, symbol in members:
            if archive == "libm.a":
                continue
            # pulled in by libm itself, or by libc's or libgcc's own members (the map names them so)
            by_libraries = any(f"{lib}(" in needed_by for lib in ("libm.a", "libc.a", "libgcc.a"))
            if not (by_libraries or symbol in STRING_FUNCTIONS
                    or (prog == "loop" and archive == "libgcc.a")):
                problems.append(f"{prog}: {archive}({member}) pulled in by {Path(needed_by).name} for {symbol}")
        if any(m for _, m, _, s in members if s in ("malloc", "_malloc_r", "_sbrk", "free")):
            problems.append(f"{prog}: the link pulled in an allocator")
    done.append("link maps (steps, loop, the firmware example): archive members only libm, its libc needs (errno) "
                "and <string.h> calls"
                + (", libgcc's soft double for the loop's plant" if tgt.precision == "float" else ""))
    if problems:
        raise BuildError(f"the {tgt.name} build breaks the firmware rules:\n  " + "\n  ".join(problems),
                         value=problems)
    return tuple(done)


def _function_table(obj: Path, step: str) -> dict[str, dict]:
    """Code and stack of each function of the controller object, and which the tracking step reaches."""
    sizes = {}
    for section, size in _sections(obj):
        if section.startswith(".text."):
            sizes[section[len(".text."):]] = size
    stack = {}
    su = obj.with_suffix(".su")
    if su.is_file():
        for line in su.read_text().splitlines():
            parts = line.split("\t")
            if len(parts) >= 2:
                stack[parts[0].rsplit(":", 1)[-1]] = int(parts[1])
    # GCC's clones: section .text.f.constprop.0 is "f.constprop" in the .su file
    stack = {**stack, **{f: stack[re.sub(r"\.\d+$", "", f)] for f in sizes if re.sub(r"\.\d+$", "", f) in stack}}
    calls = _calls(obj)
    reach, todo = set(), [step]
    while todo:
        f = todo.pop()
        if f in reach:
            continue
        reach.add(f)
        todo += [c for c in calls.get(f, ()) if c in sizes]

    def chain(f: str, seen: frozenset = frozenset()) -> int:
        inner = [chain(c, seen | {f}) for c in calls.get(f, ()) if c in sizes and c not in seen]
        return stack.get(f, 0) + max(inner, default=0)

    return {f: dict(text_bytes=n, stack_bytes=stack.get(f, 0), reachable=f in reach,
                    chain_stack_bytes=chain(f) if f in reach else stack.get(f, 0))
            for f, n in sorted(sizes.items())}


def _calls(obj: Path) -> dict[str, set[str]]:
    """Calls between the object's functions, from the relocations of each .text.<function>."""
    done = run_tool([_tool("arm-none-eabi-readelf"), "-rW", str(obj)], "arm-none-eabi-readelf")
    calls: dict[str, set[str]] = {}
    current = None
    for line in done.stdout.splitlines():
        m = re.match(r"^Relocation section '\.rel\.text\.(\S+)'", line)
        if m:
            current = m.group(1)
            calls.setdefault(current, set())
            continue
        if line.startswith("Relocation section"):
            current = None
            continue
        if current and ("R_ARM_THM_CALL" in line or "R_ARM_THM_JUMP24" in line):
            calls[current].add(line.split()[-1])
    return calls
