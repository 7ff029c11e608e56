"""Where tract loses to onnxruntime: single ops of the shipped networks at their sizes, exported
alone, one thread each (tract through its Python package, the same engine version the pipeline
links).

    python scripts/bench_tract_ops.py

Prints a Markdown table: nearest 2x Resize (every decoder upsampling), the Slice + Concat of the
circular padding (before every convolution), and two 3x3 convolutions.
"""

import importlib.metadata
import statistics
import tempfile
import time
import warnings
from pathlib import Path

import onnxruntime as ort
import torch
import torch.nn.functional as F
import tract

warnings.filterwarnings("ignore")
torch.set_num_threads(1)


def timed(f, runs=9):
    f()
    seconds = []
    for _ in range(runs):
        start = time.perf_counter()
        f()
        seconds.append(time.perf_counter() - start)
    return statistics.median(seconds)


class Up(torch.nn.Module):
    def forward(self, x):
        return F.interpolate(x, scale_factor=2.0, mode="nearest")


class CircularPad(torch.nn.Module):
    def forward(self, x):
        return torch.cat([x[..., -1:], x, x[..., :1]], dim=-1)


class Conv(torch.nn.Module):
    def __init__(self, c):
        super().__init__()
        self.conv = torch.nn.Conv2d(c, c, 3, padding=1)

    def forward(self, x):
        return self.conv(x)


def main():
    cases = [
        ("Resize nearest 2×, 16×128×256", Up(), (1, 16, 128, 256)),
        ("Slice + Concat (circular padding), 12×256×512", CircularPad(), (1, 12, 256, 512)),
        ("Conv 3×3, 12 → 12, 256×512", Conv(12), (1, 12, 256, 512)),
        ("Conv 3×3, 64 → 64, 32×64", Conv(64), (1, 64, 32, 64)),
    ]
    print(f"tract {importlib.metadata.version('tract')} (Python package) against onnxruntime {ort.__version__}, one thread, medians of 9\n")
    print("| op | tract | onnxruntime | tract / onnxruntime |")
    print("|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for k, (name, module, shape) in enumerate(cases):
            x = torch.randn(shape)
            path = str(Path(tmp) / f"op{k}.onnx")
            torch.onnx.export(module, (x,), path, input_names=["x"], opset_version=17, dynamo=False)
            model = tract.onnx().load(path)
            model.set_input_fact(0, ",".join(map(str, shape)) + ",f32")
            plan = model.into_model().into_runnable()
            options = ort.SessionOptions()
            options.intra_op_num_threads = 1
            options.inter_op_num_threads = 1
            session = ort.InferenceSession(path, options, providers=["CPUExecutionProvider"])
            xn = x.numpy()
            t_tract = timed(lambda: plan.run([xn]))
            t_ort = timed(lambda: session.run(None, {"x": xn}))
            print(f"| {name} | {1e3 * t_tract:.2f} ms | {1e3 * t_ort:.2f} ms | {t_tract / t_ort:.2f}× |")


if __name__ == "__main__":
    main()
