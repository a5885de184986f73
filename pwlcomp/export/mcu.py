"""The exported controller on a Cortex-M4F: cross-compiled, emulated, its instructions counted.

For ``benchmarks/bench_mcu.py`` and its tests. :func:`build_m4f` compiles an
exported ``pwlcomp_controller.c`` with ``arm-none-eabi-gcc`` for a Cortex-M4F
(:data:`M4F_FLAGS`: ``-mcpu=cortex-m4 -mthumb -mfloat-abi=hard
-mfpu=fpv4-sp-d16 -O2``, the strict warnings of
:data:`~pwlcomp.export.host.STRICT_FLAGS`) and links it, with newlib's ``libm``,
into a bare image (flash at ``0x08000000``, RAM at ``0x20000000``: an
STM32G4's map). :class:`M4FController` runs that image in the Unicorn emulator
(``pip install unicorn``; its Cortex-M4 model has the FPU on), one
``pwlcomp_step`` per call, and counts the instructions each step executes.

The count is of instructions issued: every instruction of every translated
block the step runs, ``IT`` and the conditional instructions whose condition
fails included (the core issues them too, a cycle each; Unicorn's
per-instruction hook leaves those out, so the blocks are decoded instead, and
the tests check the two agree on everything else). It also counts the
``VDIV.F32`` and ``VSQRT.F32`` executed, the FPU's 14-cycle instructions, for
:func:`cycle_estimate`.

Tools: Debian's ``gcc-arm-none-eabi`` and ``libnewlib-arm-none-eabi``
(``apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi``) and the
``unicorn`` package (``pip install "pwlcomp[bench]"``); :func:`missing_tools`
says which are absent.
"""

from __future__ import annotations

import importlib.util
import shutil
import struct
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

from .host import STRICT_FLAGS, run_compiler

__all__ = ["M4F_FLAGS", "CLOCK_HZ", "missing_tools", "build_m4f", "M4FBuild", "M4FController",
           "cycle_estimate", "FLASH", "RAM"]

#: the target: a Cortex-M4 with its single-precision FPU, hard-float ABI
M4F_FLAGS = ("-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16")
#: an STM32G4's clock (Hz), for the cycle budget
CLOCK_HZ = 170e6
#: (origin, length) of the emulated memories
FLASH, RAM = (0x08000000, 512 * 1024), (0x20000000, 128 * 1024)
ARM_CC = "arm-none-eabi-gcc"

_LINKER_SCRIPT = f"""
MEMORY {{
    FLASH (rx) : ORIGIN = {FLASH[0]:#x}, LENGTH = {FLASH[1] // 1024}K
    RAM (rwx) : ORIGIN = {RAM[0]:#x}, LENGTH = {RAM[1] // 1024}K
}}
SECTIONS {{
    .text : {{ *(.text*) *(.rodata*) }} > FLASH
    .ARM.exidx : {{ *(.ARM.exidx*) }} > FLASH
    .data : {{ *(.data*) }} > RAM
    .bss : {{ *(.bss*) *(COMMON) }} > RAM
    _pwlcomp_ram_end = .;
}}
"""
_ENTRY_POINTS = ("pwlcomp_step", "pwlcomp_init", "pwlcomp_state_size")


def missing_tools() -> list[str]:
    """The tools :class:`M4FController` needs that are not here (empty: all present).

    Returns
    -------
    list of str
        Among ``arm-none-eabi-gcc``, ``arm-none-eabi-nm``, ``arm-none-eabi-size``,
        ``newlib`` (its ``libm.a`` for the target) and ``unicorn``.
    """
    missing = [t for t in (ARM_CC, "arm-none-eabi-nm", "arm-none-eabi-size")
               if shutil.which(t) is None]
    if not missing:
        run = subprocess.run([ARM_CC, *M4F_FLAGS, "-print-file-name=libm.a"],
                             capture_output=True, text=True, check=False)
        if run.returncode != 0 or not Path(run.stdout.strip()).is_absolute():
            missing.append("newlib")
    try:
        found = importlib.util.find_spec("unicorn") is not None
    except (ImportError, ValueError):
        found = False
    if not found:
        missing.append("unicorn")
    return missing


@dataclass
class M4FBuild:
    """A linked Cortex-M4F image of one exported controller (from :func:`build_m4f`).

    Parameters
    ----------
    elf : pathlib.Path
        The image.
    precision : str
        The controller's ``'double'`` or ``'float32'``.
    symbols : dict
        Name -> address of every symbol of the image.
    sizes : dict
        ``text``, ``data``, ``bss`` (bytes) of the controller's object alone
        (``object_*``) and of the linked image with what it takes from libm.
    soft_double : list of str
        The ``__aeabi_d*`` routines (software double precision) the image
        calls: none for a float32 build.
    """

    elf: Path
    precision: str
    symbols: dict = field(default_factory=dict)
    sizes: dict = field(default_factory=dict)
    soft_double: list = field(default_factory=list)


def _size(path: Path) -> dict:
    out = subprocess.run(["arm-none-eabi-size", str(path)], capture_output=True, text=True,
                         check=True).stdout.splitlines()[1].split()
    return {"text": int(out[0]), "data": int(out[1]), "bss": int(out[2])}


def build_m4f(source, out_dir, precision: str) -> M4FBuild:
    """Cross-compile an exported controller for the Cortex-M4F and link a bare image.

    Parameters
    ----------
    source : str or os.PathLike
        The exported ``pwlcomp_controller.c`` (its header beside it).
    out_dir : str or os.PathLike
        Where the object, the linker script and the image go.
    precision : {'double', 'float32'}
        The precision it was exported in.

    Returns
    -------
    M4FBuild

    Raises
    ------
    RuntimeError
        If the cross-compiler is missing or reports anything.
    """
    source, out = Path(source), Path(out_dir)
    obj, elf, ld = out / "pwlcomp_controller.o", out / "pwlcomp_controller.elf", out / "m4f.ld"
    ld.write_text(_LINKER_SCRIPT)
    run_compiler([ARM_CC, *M4F_FLAGS, *STRICT_FLAGS, "-ffunction-sections", "-fdata-sections",
                  "-c", str(source), "-o", str(obj)], source)
    run_compiler([ARM_CC, *M4F_FLAGS, "-nostartfiles", "--specs=nosys.specs", "-T", str(ld),
                  "-Wl,--gc-sections", *[f"-Wl,-u,{e}" for e in _ENTRY_POINTS],
                  "-Wl,-e,pwlcomp_step", str(obj), "-lm", "-o", str(elf)], obj)
    nm = subprocess.run(["arm-none-eabi-nm", str(elf)], capture_output=True, text=True,
                        check=True).stdout
    symbols = {p[2]: int(p[0], 16) for p in (line.split() for line in nm.splitlines())
               if len(p) == 3}
    sizes = {f"object_{k}": v for k, v in _size(obj).items()} | _size(elf)
    return M4FBuild(elf, precision, symbols, sizes,
                    sorted(s for s in symbols if s.startswith("__aeabi_d")))


def _segments(elf: Path):
    """``(address, bytes)`` of every loadable segment of a 32-bit little-endian ELF."""
    data = elf.read_bytes()
    if data[:4] != b"\x7fELF" or data[4] != 1 or data[5] != 1:
        raise ValueError(f"{elf} is not a 32-bit little-endian ELF file")
    phoff = struct.unpack_from("<I", data, 28)[0]
    phentsize, phnum = struct.unpack_from("<HH", data, 42)
    for i in range(phnum):
        p_type, off, vaddr, _, filesz, memsz = struct.unpack_from("<6I", data,
                                                                  phoff + i * phentsize)
        if p_type == 1:  # PT_LOAD
            yield vaddr, data[off:off + filesz] + b"\0" * (memsz - filesz)


def _thumb_counts(code: bytes) -> tuple[int, int, int]:
    """``(instructions, VDIV/VSQRT, IT)`` in a block of Thumb-2 code."""
    i = n = slow = it = 0
    while i + 1 < len(code):
        hw = code[i] | code[i + 1] << 8
        if hw >> 11 in (0b11101, 0b11110, 0b11111):  # a 32-bit instruction
            hw2 = code[i + 2] | code[i + 3] << 8 if i + 3 < len(code) else 0
            if ((hw & 0xFFB0) == 0xEE80 and (hw2 & 0x0E50) == 0x0A00) or (
                    (hw & 0xFFBF) == 0xEEB1 and (hw2 & 0x0ED0) == 0x0AC0):
                slow += 1  # VDIV.F32 / VSQRT.F32 (and their .F64 forms, absent here)
            i += 4
        else:
            it += (hw & 0xFF00) == 0xBF00 and (hw & 0x000F) != 0
            i += 2
        n += 1
    return n, slow, it


class M4FController:
    """An :class:`M4FBuild` in the Unicorn emulator: ``reset()``, ``step(w_d, w, T)``.

    Parameters
    ----------
    build : M4FBuild
        The image.
    count : bool
        Count the instructions of every step (``instructions``, about 5
        times slower); off, the emulator only runs.

    Attributes
    ----------
    instructions, slow, it : list of int
        Per step: instructions executed, of which ``VDIV``/``VSQRT`` and ``IT``.
    state_size : int
        ``pwlcomp_state_size()`` (bytes).
    uc : unicorn.Uc
        The emulator (flash and RAM mapped as :data:`FLASH` and :data:`RAM`).
    """

    _RET = FLASH[0] + FLASH[1] - 0x100   # a return address in flash: the emulation stops there
    _STACK = RAM[0] + RAM[1]
    _STACK_PAINT = 8 * 1024              # bytes below the stack's top painted to find its depth

    def __init__(self, build: M4FBuild, count: bool = True):
        import unicorn as uc  # noqa: PLC0415 - optional (the bench extra)
        from unicorn import arm_const as A  # noqa: PLC0415, N812

        self._A, self.build = A, build
        self.uc = uc.Uc(uc.UC_ARCH_ARM, uc.UC_MODE_THUMB | uc.UC_MODE_MCLASS)
        self.uc.ctl_set_cpu_model(A.UC_CPU_ARM_CORTEX_M4)
        for origin, length in (FLASH, RAM):
            self.uc.mem_map(origin, length)
        for address, blob in _segments(build.elf):
            self.uc.mem_write(address, blob)
        self.uc.mem_write(self._RET, b"\x00\xbf\x00\xbf")  # nop; nop
        self._state = (build.symbols.get("_pwlcomp_ram_end", RAM[0]) + 7) & ~7
        self.instructions: list[int] = []
        self.slow: list[int] = []
        self.it: list[int] = []
        self._blocks: dict[tuple[int, int], tuple[int, int, int]] = {}
        self._now, self._count = [0, 0, 0], count
        if count:
            self.uc.hook_add(uc.UC_HOOK_BLOCK, self._block, begin=FLASH[0], end=self._RET - 1)
        self.state_size = self._call("pwlcomp_state_size", ())
        self.reset()

    def _block(self, emu, address, size, _user):
        c = self._blocks.get((address, size))
        if c is None:
            c = self._blocks[address, size] = _thumb_counts(bytes(emu.mem_read(address, size)))
        for i in range(3):
            self._now[i] += c[i]

    def _call(self, name: str, args, r0: int = 0):
        A, emu = self._A, self.uc
        emu.reg_write(A.UC_ARM_REG_SP, self._STACK)
        emu.reg_write(A.UC_ARM_REG_LR, self._RET | 1)
        emu.reg_write(A.UC_ARM_REG_R0, r0)
        single = self.build.precision == "float32"
        for i, v in enumerate(args):
            if single:
                emu.reg_write(A.UC_ARM_REG_S0 + i, struct.unpack("<I", struct.pack("<f", v))[0])
            else:
                emu.reg_write(A.UC_ARM_REG_D0 + i, struct.unpack("<Q", struct.pack("<d", v))[0])
        emu.emu_start(self.build.symbols[name] | 1, self._RET)
        if name == "pwlcomp_state_size":
            return emu.reg_read(A.UC_ARM_REG_R0)
        if single:
            return struct.unpack("<f", struct.pack("<I", emu.reg_read(A.UC_ARM_REG_S0)
                                                   & 0xFFFFFFFF))[0]
        return struct.unpack("<d", struct.pack("<Q", emu.reg_read(A.UC_ARM_REG_D0)))[0]

    def reset(self) -> None:
        """``pwlcomp_init``, and the stack painted afresh (for :meth:`stack_bytes`)."""
        self.uc.mem_write(self._STACK - self._STACK_PAINT, b"\xa5" * self._STACK_PAINT)
        self._call("pwlcomp_init", (), r0=self._state)

    def step(self, w_d: float, w: float, T: float) -> float:
        """One ``pwlcomp_step`` in the emulator -> ``u_k`` (widened exactly to a float).

        Parameters
        ----------
        w_d, w, T : float
            The reference, the measured velocity and actuator output (rounded
            to float for a float32 build, as ``ctypes`` does on the host).

        Returns
        -------
        float
        """
        self._now[:] = [0, 0, 0]
        u = self._call("pwlcomp_step", (w_d, w, T), r0=self._state)
        if self._count:
            self.instructions.append(self._now[0])
            self.slow.append(self._now[1])
            self.it.append(self._now[2])
        return u

    def stack_bytes(self) -> int:
        """The deepest the stack has been since :meth:`reset` (bytes).

        Returns
        -------
        int
        """
        painted = bytes(self.uc.mem_read(self._STACK - self._STACK_PAINT, self._STACK_PAINT))
        untouched = len(painted) - len(painted.lstrip(b"\xa5"))
        return self._STACK_PAINT - untouched


def cycle_estimate(instructions: float, slow: float) -> float:
    """Cycles of a step on a Cortex-M4F: 1 per instruction, 14 per ``VDIV``/``VSQRT``.

    The assumption (a lower estimate): single issue at one instruction per
    cycle from zero-wait-state memory (an STM32G4 at 170 MHz runs from flash
    with 4 wait states behind its ART accelerator, which hides them in
    loops), and ``VDIV.F32``/``VSQRT.F32`` at their 14 cycles. Loads and
    stores (2 cycles unless pipelined) and taken branches (2-4) cost more:
    allow up to 1.5 times this.

    Parameters
    ----------
    instructions : float
        Instructions executed per step.
    slow : float
        Of which ``VDIV.F32``/``VSQRT.F32``.

    Returns
    -------
    float

    Examples
    --------
    >>> cycle_estimate(2800, 20)
    3060
    """
    return instructions + 13 * slow
