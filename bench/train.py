"""Benchmark: triplets/s of a full training step (augment, forward, warp, loss, backward, Adam step) at 192x96 and
384x224, on the CPU (and CUDA when present), and depth inference images/s at 384x224 by several paths.

Run: .venv/bin/python bench/train.py [--steps 6] [--batch-size 4] [--threads 2] [--skip-train] [--skip-infer]
          [--checkpoint best.pt]
"""

from __future__ import annotations

import argparse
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


ROUNDS = 3  # timed rounds per training measurement: the best and the mean are printed (the machine is shared)


def bench_train(seq: Path, width: int, height: int, batch: int, steps: int, device: str,
                bf16: bool = False) -> tuple[float, float]:
    src = open_folder(str(seq), width, height, 1, 0.03, 0.0, False)
    data = TripletData([src], [], None, 0, AugmentSettings())
    model = DepthPoseModel().to(device).train()
    opt = torch.optim.Adam(model.parameters(), lr=2e-4)
    items = data.epoch_items(0)
    items = (items * (batch // max(len(items), 1) + 1))[:batch]

    def step():
        b = data.batch(0, range(batch), items)
        loss = training_loss(model, b, ObjectiveSettings(bf16=bf16), device)["loss"]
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
    return max(rates), sum(rates) / len(rates)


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
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads, cuda {torch.cuda.is_available()}")
    devices = ["cpu"] + (["cuda"] if torch.cuda.is_available() else [])
    if not args.skip_train:
        with tempfile.TemporaryDirectory() as tmp:
            for w, h in ((192, 96), (384, 224)):
                seq = write_analytic_sequence(Path(tmp) / f"s{w}", width=w, height=h, frames=5)
                for dev in devices:
                    for precision in ("fp32", "bf16"):
                        best, mean = bench_train(seq, w, h, args.batch_size, args.steps, dev, precision == "bf16")
                        print(f"train step {w}x{h} {dev} {precision} batch {args.batch_size}: {best:.2f} triplets/s "
                              f"(best of {ROUNDS} rounds of {args.steps} steps; mean {mean:.2f})")
    if not args.skip_infer:
        for name, (rate, accuracy) in bench_inference(384, 224, args.infer_n, args.threads, args.checkpoint).items():
            print(f"inference 384x224 {name}: {rate:.1f} images/s" + (f"  ({accuracy})" if accuracy else ""))


if __name__ == "__main__":
    main()
