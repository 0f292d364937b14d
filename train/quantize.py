"""Static int8 quantisation of an exported depth model (onnxruntime): the fast CPU inference path.

Weights are quantised per output channel (int8) and activations per tensor (uint8) with ranges calibrated
on real images the user gives (a training sequence's rgb/ folder is the natural choice), in the QDQ format
that onnxruntime fuses into int8 convolutions (VNNI where the CPU has it). Dynamic quantisation, which
needs no calibration, turns convolutions into ConvInteger, which measured 5x slower than float here.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from render.images import list_images, read_rgb
from scenegen.errors import UserError


def calibration_batches(folder: str | Path, predictor, max_images: int) -> list[np.ndarray]:
    """Up to max_images images of a folder, evenly spread, as (1, 3, H, W) float32 in [0, 1], each as the model
    sees it (predictor.canvas: at the model's angular resolution, with the camera train/image_cameras.py finds)."""
    from train.image_cameras import FolderCameras

    folder = Path(folder)
    if not folder.is_dir():
        raise UserError(f"--calibration {folder} is not a folder of images")
    paths = list_images(folder)
    if not paths:
        raise UserError(f"--calibration {folder} holds no images (.jpg, .png, .tif)")
    chosen = [paths[int(i)] for i in np.unique(np.linspace(0, len(paths) - 1, min(max_images, len(paths))).round())]
    cameras = FolderCameras(folder)
    return [predictor.canvas(read_rgb(p), cameras(p)[0]).numpy() for p in chosen]


def quantize_int8(fp32_path: str | Path, int8_path: str | Path, batches: list[np.ndarray]) -> None:
    """Write the int8 (QDQ) version of an ONNX model, calibrated on batches of its input "image"."""
    from onnxruntime.quantization import CalibrationDataReader, QuantFormat, QuantType, quantize_static
    from onnxruntime.quantization.shape_inference import quant_pre_process

    class Reader(CalibrationDataReader):
        def __init__(self):
            self.remaining = iter(batches)

        def get_next(self):
            batch = next(self.remaining, None)
            return None if batch is None else {"image": batch}

    prepared = Path(int8_path).with_name(Path(int8_path).name + ".prepared.onnx")
    quiet = logging.getLogger()
    level = quiet.level
    quiet.setLevel(logging.ERROR)  # the quantiser warns once per padding Slice of the decoder
    try:
        quant_pre_process(str(fp32_path), str(prepared))
        quantize_static(str(prepared), str(int8_path), Reader(), quant_format=QuantFormat.QDQ, per_channel=True,
                        activation_type=QuantType.QUInt8, weight_type=QuantType.QInt8)
    finally:
        quiet.setLevel(level)
        prepared.unlink(missing_ok=True)
