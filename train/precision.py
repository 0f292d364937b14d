"""The precision the network trains in: fp32, bf16, or auto (bf16 only where the hardware computes it natively).

Measured (BENCHMARKS.md, "Training throughput"): bfloat16 autocast is 1.1-1.6x faster than float32 on a CPU
with AVX512-BF16, and about 10x slower on one without it (an AMD EPYC with AVX2 only), where PyTorch
emulates it. So bf16 is a choice for the machine, not for the model; auto makes it per machine.
"""

from __future__ import annotations

import torch

PRECISIONS = ("fp32", "bf16", "auto")


def native_bf16(device: torch.device) -> bool:
    """Does this device compute bfloat16 in hardware (CUDA with bf16; a CPU with AVX512-BF16 or AMX)?"""
    if device.type == "cuda":
        return torch.cuda.is_bf16_supported()
    return bool(torch.cpu._is_avx512_bf16_supported() or torch.cpu._is_amx_tile_supported())


def resolve_precision(name: str, device: torch.device, log=print) -> str:
    """'fp32' or 'bf16' for --precision name on device; warns when bf16 was asked for on hardware that emulates it."""
    native = native_bf16(device)
    if name == "auto":
        return "bf16" if native else "fp32"
    if name == "bf16" and not native:
        log(f"warning: --precision bf16 on {device}, which has no native bfloat16 (no AVX512-BF16 or AMX): "
            f"PyTorch emulates it, measured about 10x slower than fp32; --precision auto or fp32 avoids that")
    return name
