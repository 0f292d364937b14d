"""ONNX export of the depth path of a checkpoint: (1, 3, H, W) image in [0, 1] (with --attitude-input models
(1, 5, H, W): the image and train/attitude.py's two attitude maps) -> (1, 1, H, W) depth in metres, in float32 or
(calibrated) int8."""

from __future__ import annotations

import json
from pathlib import Path

import torch

from scenegen.atomic import atomic_path
from train.attitude import ATTITUDE_CHANNELS
from train.checkpoint import load_checkpoint, model_from_checkpoint
from train.inference import DepthPredictor, checkpoint_camera
from train.networks import DepthOnly
from train.quantize import calibration_batches, quantize_int8

OPSET = 17


def export_onnx(checkpoint: str | Path, onnx_path: str | Path, int8_calibration: str | Path | None = None,
                calibration_images: int = 32) -> Path:
    """Write the model (fixed batch 1 at the checkpoint's resolution); metadata goes into the ONNX metadata.

    With int8_calibration (a folder of images like the ones the model will see), the file is the static int8
    model of train/quantize.py instead of float32."""
    import onnx

    record = load_checkpoint(checkpoint)
    width, height = record["resolution"]
    model = model_from_checkpoint(record, checkpoint)
    predictor = DepthPredictor(model, (width, height), "cpu", camera=checkpoint_camera(record))
    batches = calibration_batches(int8_calibration, predictor, calibration_images) if int8_calibration else None
    net = DepthOnly(model).eval()
    channels = 3 + (ATTITUDE_CHANNELS if model.attitude_input else 0)
    dummy = torch.rand(1, channels, height, width)
    onnx_path = Path(onnx_path)
    with atomic_path(onnx_path) as tmp:
        # The TorchScript exporter (dynamo=False): the dynamo exporter needs onnxscript, which is not installed.
        torch.onnx.export(net, (dummy,), str(tmp), input_names=["image"], output_names=["depth"],
                          opset_version=OPSET, dynamo=False)
        if batches is not None:
            quantize_int8(tmp, tmp, batches)
        exported = onnx.load(str(tmp))
        precision = f"int8 (static, calibrated on {len(batches)} images)" if batches is not None else "float32"
        for key, value in {"architecture": record["architecture"], "resolution": json.dumps([width, height]),
                           "input": (f"image (1, {channels}, H, W): RGB in [0, 1]"
                                     + (", then each pixel ray's elevation sine and off-axis cosine (train/attitude.py)"
                                        if model.attitude_input else "")),
                           "output": "depth (1, 1, H, W) metres", "attitude_input": json.dumps(model.attitude_input),
                           "min_depth": str(record["min_depth"]), "max_depth": str(record["max_depth"]),
                           "depth_output": record.get("depth_output", "disparity"), "precision": precision,
                           **({"camera": json.dumps(record["camera"])} if record.get("camera") else {})}.items():
            entry = exported.metadata_props.add()
            entry.key, entry.value = key, value
        onnx.save(exported, str(tmp))
    return onnx_path
