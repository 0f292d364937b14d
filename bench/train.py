"""Benchmark: triplets/s of a full training step with `--supervision depth` (batch, augment, forward, depth loss,
warp and photometric loss, backward, Adam step) at 192x96 and 384x224, on the CPU (and CUDA when present), the
milliseconds of each of those parts (under torch.profiler, whose own cost makes them add up to more than a
step), and depth inference images/s at 384x224 by several paths.

Run: .venv/bin/python bench/train.py [--steps 6] [--batch-size 4] [--threads 2] [--skip-train] [--skip-infer]
          [--checkpoint best.pt] [--precisions fp32,bf16]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

# This file is named like the package it measures: keep `import train` from finding the script itself.
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import torch

from train.analytic_scene import write_analytic_sequence
from train.augment import AugmentSettings
from train.datasets import TripletData, open_folder
from train.networks import DepthOnly, DepthPoseModel
from train.objective import ObjectiveSettings, training_loss
from train.precision import native_bf16


ROUNDS = 3  # timed rounds per training measurement: the best and the mean are printed (the machine is shared)


def _parts(step, device: str, rounds: int) -> dict[str, float]:
    """Milliseconds per step of each part, from `rounds` steps under torch.profiler: the objective's own
    record_function labels (train/objective.py) for the forward parts, the profiler's autograd and optimizer
    events for the backward and the Adam step, and the "batch" label of the step for the batch assembly."""
    from torch.profiler import ProfilerActivity, profile

    activities = [ProfilerActivity.CPU] + ([ProfilerActivity.CUDA] if device == "cuda" else [])
    with profile(activities=activities) as prof:
        for _ in range(rounds):
            step()
    totals = {}
    for event in prof.key_averages():
        name = event.key
        if name.startswith("objective: ") or name.startswith("Optimizer.step") or name == "batch":
            part = name.removeprefix("objective: ").split("#")[0]
        elif name.startswith("autograd::engine::evaluate_function"):
            part = "backward"
        else:
            continue
        totals[part] = totals.get(part, 0.0) + event.cpu_time_total / 1000.0 / rounds
    return totals


def bench_train(seq: Path, width: int, height: int, batch: int, steps: int, device: str,
                bf16: bool = False, fused_adam: bool = True) -> tuple[float, float, dict[str, float]]:
    """(best triplets/s, mean triplets/s, ms per step of each part) of a training step with depth supervision."""
    from torch.profiler import record_function

    src = open_folder(str(seq), width, height, 1, 0.03, 0.0, False)
    src.supervised = True
    data = TripletData([src], [], None, 0, AugmentSettings(), supervised=True)
    model = DepthPoseModel().to(device).train()
    opt = torch.optim.Adam(model.parameters(), lr=2e-4, fused=fused_adam)     # fused: as train/trainer.py
    settings = ObjectiveSettings(bf16=bf16, supervision="depth")
    items = data.epoch_items(0)
    items = (items * (batch // max(len(items), 1) + 1))[:batch]

    def step():
        with record_function("batch"):
            b = data.batch(0, range(batch), items)
        loss = training_loss(model, b, settings, device)["loss"]
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        if device == "cuda":
            torch.cuda.synchronize()

    step()  # warm-up (allocations, oneDNN kernel choice)
    step()
    rates = []
    for _ in range(ROUNDS):
        t = time.perf_counter()
        for _ in range(steps):
            step()
        rates.append(batch * steps / (time.perf_counter() - t))
    return max(rates), sum(rates) / len(rates), _parts(step, device, steps)


def _rate(fn, n: int) -> float:
    fn()
    t = time.perf_counter()
    for _ in range(n):
        fn()
    return n / (time.perf_counter() - t)


def _inference_net(checkpoint: str | None) -> DepthOnly:
    if checkpoint:
        from train.checkpoint import load_checkpoint, model_from_checkpoint

        return DepthOnly(model_from_checkpoint(load_checkpoint(checkpoint), checkpoint)).eval()
    torch.manual_seed(0)
    return DepthOnly(DepthPoseModel()).eval()


def _images(width: int, height: int, n: int) -> list:
    """n real photos (../shared/data/real/lewis) at width x height as (1, 3, H, W) float arrays; random without them."""
    from train.quantize import calibration_batches

    photos = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "real" / "lewis" / "images"
    if photos.is_dir():
        return calibration_batches(photos, (width, height), n)
    return [torch.rand(1, 3, height, width).numpy() for _ in range(n)]


def bench_inference(width: int, height: int, n: int, threads: int, checkpoint: str | None) -> dict[str, str]:
    """images/s of each inference path, and (for the reduced-precision ones) the median relative depth
    difference to PyTorch float32 over real photos."""
    import numpy as np

    net = _inference_net(checkpoint)
    photos = _images(width, height, 16)
    x = torch.from_numpy(photos[0])
    reference = [net(torch.from_numpy(p)).detach().numpy() for p in photos[:8]]

    def difference(run) -> str:
        return f"median |d - d_fp32| / d_fp32 = {np.median([np.median(np.abs(run(p) - r) / r) for p, r in zip(photos, reference)]):.2%}"

    out = {}
    with torch.inference_mode():
        out["pytorch eager fp32"] = (_rate(lambda: net(x), n), "")
        net_cl = net.to(memory_format=torch.channels_last)
        x_cl = x.contiguous(memory_format=torch.channels_last)
        out["pytorch channels-last"] = (_rate(lambda: net_cl(x_cl), n), "")

        def bf16(inp):
            with torch.autocast("cpu", dtype=torch.bfloat16):
                return net_cl(inp.contiguous(memory_format=torch.channels_last)).float()

        out["pytorch channels-last bf16 autocast"] = (_rate(lambda: bf16(x), n),
                                                      difference(lambda p: bf16(torch.from_numpy(p)).numpy()))
    try:
        import onnxruntime as ort

        from train.quantize import quantize_int8
    except ImportError:
        print("  (onnxruntime not installed)")
        return out
    net = _inference_net(checkpoint)
    with tempfile.TemporaryDirectory() as tmp:
        path, qpath = Path(tmp) / "m.onnx", Path(tmp) / "m8.onnx"
        torch.onnx.export(net, (x,), str(path), input_names=["image"], output_names=["depth"], opset_version=17,
                          dynamo=False)
        quantize_int8(path, qpath, photos)
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = threads
        for name, model in (("onnxruntime fp32", path), ("onnxruntime int8 (static, calibrated)", qpath)):
            sess = ort.InferenceSession(str(model), opts, providers=["CPUExecutionProvider"])
            run = lambda p: sess.run(None, {"image": p})[0]  # noqa: E731
            out[name] = (_rate(lambda: run(photos[0]), n), difference(run))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=6)
    parser.add_argument("--batch-size", type=int, default=4)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--infer-n", type=int, default=20)
    parser.add_argument("--skip-train", action="store_true")
    parser.add_argument("--skip-infer", action="store_true")
    parser.add_argument("--checkpoint", help="trained weights for the inference paths (their accuracy is compared)")
    parser.add_argument("--loop-adam", action="store_true",
                        help="Adam's loop over the parameters instead of the fused step train/trainer.py uses (before)")
    parser.add_argument("--precisions", default="fp32,bf16",
                        help="training precisions to measure (bf16 is ~10x slower on CPUs without AVX512-BF16)")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads, cuda {torch.cuda.is_available()}, "
          f"CPU bf16 native {native_bf16(torch.device('cpu'))}, "
          f"load {'/'.join(f'{v:.1f}' for v in os.getloadavg())}")
    devices = ["cpu"] + (["cuda"] if torch.cuda.is_available() else [])
    if not args.skip_train:
        with tempfile.TemporaryDirectory() as tmp:
            for w, h in ((192, 96), (384, 224)):
                seq = write_analytic_sequence(Path(tmp) / f"s{w}", width=w, height=h, frames=5)
                for dev in devices:
                    for precision in args.precisions.split(","):
                        best, mean, parts = bench_train(seq, w, h, args.batch_size, args.steps, dev, precision == "bf16",
                                                        fused_adam=not args.loop_adam)
                        print(f"train step {w}x{h} {dev} {precision} batch {args.batch_size}, supervision depth: "
                              f"{best:.2f} triplets/s (best of {ROUNDS} rounds of {args.steps} steps; mean {mean:.2f}); "
                              f"ms per step: " + ", ".join(f"{k} {v:.0f}" for k, v in parts.items()))
    if not args.skip_infer:
        for name, (rate, accuracy) in bench_inference(384, 224, args.infer_n, args.threads, args.checkpoint).items():
            print(f"inference 384x224 {name}: {rate:.1f} images/s" + (f"  ({accuracy})" if accuracy else ""))


if __name__ == "__main__":
    main()
