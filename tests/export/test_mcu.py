"""The float32 export on an emulated Cortex-M4F: the same closed loop as the host build.

The emulated runs need ``arm-none-eabi-gcc`` with newlib and ``unicorn`` (they skip
without them; ``benchmarks/bench_mcu.py`` says how to get them). The
instruction-count targets are the benchmark's gates, not asserted here.
The Thumb-2 decoder is checked on encodings from the ARMv7-M reference manual.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import pwlcomp as pc
from pwlcomp.export import CController, compile_c, drive, export_c
from pwlcomp.export.mcu import _thumb_counts, cycle_estimate, missing_tools

MISSING = missing_tools()
needs_tools = pytest.mark.skipif(bool(MISSING), reason=f"missing {', '.join(MISSING)}")


@pytest.mark.parametrize("code, counts", [
    (bytes.fromhex("00bf"), (1, 0, 0)),                    # nop (hint, mask 0: not IT)
    (bytes.fromhex("c8bf"), (1, 0, 1)),                    # it gt
    (bytes.fromhex("88ee800a"), (1, 1, 0)),                # vdiv.f32 s0, s17, s0
    (bytes.fromhex("c7ee276a"), (1, 1, 0)),                # vdiv.f32 s13, s14, s15 (D = 1)
    (bytes.fromhex("f1eec09a"), (1, 1, 0)),                # vsqrt.f32 s19, s0
    (bytes.fromhex("20ee010a"), (1, 0, 0)),                # vmul.f32 s0, s0, s2
    (bytes.fromhex("b0eec00a"), (1, 0, 0)),                # vabs.f32 s0, s0 (not vsqrt)
    (bytes.fromhex("2de9f041" "c8bf" "0146" "7047"), (4, 0, 1)),  # push.w, it gt, movgt, bx lr
])
def test_thumb_decoder(code, counts):
    assert _thumb_counts(code) == counts


def test_cycle_estimate():
    assert cycle_estimate(1000, 0) == 1000 and cycle_estimate(1000, 2) == 1026


@pytest.fixture(scope="module")
def m4f(tmp_path_factory):
    from pwlcomp.export.mcu import M4FController, build_m4f

    out = {}
    v2 = pc.design_for_sampling(dataclasses.replace(
        pc.PaperConfig(), compensator=pc.CompensatorParams(use_nn=False)), 1e-3)
    for name, cfg, mode, precision in (
            ("nn", pc.design_for_sampling(None, 1e-3), "nn", "float32"),
            ("v2 alone", v2, "nn", "float32"),
            ("adaptive", pc.design_for_sampling(None, 1e-3), "adaptive_inverse", "float32"),
            ("nn double", pc.design_for_sampling(None, 1e-3), "nn", "double")):
        folder = tmp_path_factory.mktemp("m4f")
        src = export_c(cfg, folder, mode=mode, precision=precision)[1]
        build = build_m4f(src, folder, precision)
        out[name] = (cfg, mode, build, M4FController(build),
                     CController(compile_c(src), precision))
    return out


@needs_tools
@pytest.mark.parametrize("name", ["nn", "v2 alone", "adaptive"])
def test_emulated_closed_loop_is_the_host_float_build_bit_for_bit(m4f, name):
    cfg, mode, _, emu, host = m4f[name]
    for reference in ("sine", "square"):
        emu.reset()
        host.reset()
        a = drive(cfg, emu.step, reference, 1.0, mode=mode)
        b = drive(cfg, host.step, reference, 1.0, mode=mode)
        np.testing.assert_array_equal(a["u"], b["u"])
        np.testing.assert_array_equal(a["w"], b["w"])
    assert len(emu.instructions) == 2 * 1001


@needs_tools
def test_no_software_double_in_a_float32_image(m4f):
    assert m4f["nn"][2].soft_double == [] and m4f["adaptive"][2].soft_double == []
    assert "__aeabi_dmul" in m4f["nn double"][2].soft_double  # the check sees them


@needs_tools
def test_the_double_image_on_the_m4f_is_the_host_double_build(m4f):
    cfg, mode, _, emu, host = m4f["nn double"]
    emu.reset()
    host.reset()
    a = drive(cfg, emu.step, "sine", 0.05, mode=mode)
    b = drive(cfg, host.step, "sine", 0.05, mode=mode)
    np.testing.assert_array_equal(a["u"], b["u"])


def _expand(code: bytes, address: int):
    """``(address, in an IT block)`` of each instruction of a block (IT: mask's low set bit)."""
    out, i, left = [], 0, 0
    while i < len(code):
        hw = code[i] | code[i + 1] << 8
        size = 4 if hw >> 11 in (0b11101, 0b11110, 0b11111) else 2
        out.append((address + i, left > 0))
        left = max(left - 1, 0)
        if size == 2 and (hw & 0xFF00) == 0xBF00 and hw & 0xF:
            left = 4 - ((hw & 0xF) & -(hw & 0xF)).bit_length() + 1
        i += size
    return out


@needs_tools
def test_block_counts_agree_with_the_instruction_hook(m4f):
    """Unicorn's per-instruction hook leaves out the conditional instructions of an IT block
    whose condition fails (the core still issues them): the decoded blocks must hold every
    instruction the hook reports, in order, and only such instructions besides."""
    import unicorn

    from pwlcomp.export.mcu import FLASH, M4FController

    emu = M4FController(m4f["nn"][2])
    seen, blocks = [], []
    emu.uc.hook_add(unicorn.UC_HOOK_CODE, lambda uc, a, s, u: seen.append(a),
                    begin=FLASH[0], end=emu._RET - 1)
    emu.uc.hook_add(unicorn.UC_HOOK_BLOCK, lambda uc, a, s, u: blocks.append(
        _expand(bytes(uc.mem_read(a, s)), a)), begin=FLASH[0], end=emu._RET - 1)
    rng = np.random.default_rng(2)
    skipped = 0
    for _ in range(20):
        seen.clear()
        blocks.clear()
        emu.step(*rng.normal(size=3))
        decoded = [x for b in blocks for x in b]
        assert emu.instructions[-1] == len(decoded)
        j = 0
        for address, conditional in decoded:
            if j < len(seen) and seen[j] == address:
                j += 1
            else:
                assert conditional, hex(address)
                skipped += 1
        assert j == len(seen)
    assert skipped > 0 and sum(emu.slow) > 0 and sum(emu.it) > 0


@needs_tools
def test_stack_and_state(m4f):
    _, _, build, emu, host = m4f["nn"]
    assert emu.state_size == host.size       # the same struct on both (float on both)
    emu.reset()
    emu.step(1.0, 0.0, 0.0)
    assert 0 < emu.stack_bytes() < 1024
    assert build.sizes["object_text"] < build.sizes["text"]   # libm's tanhf & co. linked in
