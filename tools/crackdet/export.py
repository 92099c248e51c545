#!/usr/bin/python3
"""Fold BatchNorm, quantize post-training (integer-only scheme) and write the .gcm model file.

  /usr/bin/python3 tools/crackdet/export.py --checkpoint build/crackdet/crackdet-v1.pt \
      --out models/crackdet-v1.gcm

Scheme (core/vision/quant.hpp runs it):
  weights: per output channel, symmetric int8 in [-127, 127], s_w[c] = max|w[c]| / 127
  activations: per tensor, asymmetric int8, range from calibration on training images
    (the 1e-5 and 1 - 1e-5 quantiles of sampled values, widened to include 0)
  bias: int32 at scale s_in · s_w[c]
  requantization: M = s_in · s_w[c] / s_out = multiplier · 2^-31 · 2^-shift, multiplier in [2^30, 2^31)
  tensors joined by upsample / concat share one scale and zero point (calibrated jointly).
The input is fixed at scale 1/255, zero point -128 (q = pixel - 128) and float input pixel / 255.
"""
import argparse
import math
import os
import struct
import sys
import zlib

import numpy as np
import torch
import torch.nn.functional as F

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from crackdet import data, metrics  # noqa: E402
from crackdet.model import GRAPH, OUTPUT_TENSOR, TENSOR_CHANNELS, TENSOR_DOWN, CrackNet  # noqa: E402

MAGIC = b"GCMF"
VERSION = 1
HEADER_BYTES = 36
KIND = {"conv": 1, "up2": 2, "concat": 3}


def fold(layer):
    """ConvBnRelu -> (float32 weights [cout][k][k][cin], bias [cout])."""
    w = layer.conv.weight.detach().double()
    b = layer.conv.bias.detach().double() if layer.conv.bias is not None else torch.zeros(w.shape[0], dtype=torch.float64)
    if layer.bn is not None:
        bn = layer.bn
        g = bn.weight.detach().double() / torch.sqrt(bn.running_var.double() + bn.eps)
        w = w * g[:, None, None, None]
        b = (b - bn.running_mean.double()) * g + bn.bias.detach().double()
    return w.float(), b.float()


def run_folded(folded, x):
    """Float inference with folded weights; returns every tensor (index -> N×C×H×W)."""
    t = {0: x}
    for kind, name, ins, out in GRAPH:
        if kind == "conv":
            w, b, k, s, relu = folded[name]
            y = F.conv2d(t[ins[0]], w, b, stride=s, padding=k // 2)
            t[out] = F.relu(y) if relu else y
        elif kind == "up2":
            t[out] = F.interpolate(t[ins[0]], scale_factor=2, mode="nearest")
        else:
            t[out] = torch.cat([t[i] for i in ins], 1)
    return t


def quant_groups():
    """Tensors that must share quantization (upsample and concat are copies)."""
    parent = list(range(len(TENSOR_CHANNELS)))

    def find(a):
        while parent[a] != a:
            a = parent[a]
        return a

    for kind, _, ins, out in GRAPH:
        if kind in ("up2", "concat"):
            for i in ins:
                parent[find(i)] = find(out)
    return [find(i) for i in range(len(TENSOR_CHANNELS))]


def quantize_multiplier(m):
    if m <= 0.0:
        return 0, 0
    mant, exp = math.frexp(m)  # m = mant * 2^exp, mant in [0.5, 1)
    q = int(round(mant * (1 << 31)))
    if q == (1 << 31):
        q //= 2
        exp += 1
    shift = -exp
    if exp > 0:
        raise SystemExit(f"requantization multiplier {m} >= 1 is not supported by the format")
    if shift > 31:
        return 0, 0
    return q, shift


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--checkpoint", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--data", default="/work/shared/data/cracks")
    ap.add_argument("--calib-images", type=int, default=64)
    ap.add_argument("--splits-dir", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "splits"))
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)

    ck = torch.load(args.checkpoint, map_location="cpu")
    model = CrackNet()
    model.load_state_dict(ck["model"])
    model.eval()
    folded = {}
    for kind, name, _, _ in GRAPH:
        if kind == "conv":
            layer = getattr(model, name)
            w, b = fold(layer)
            folded[name] = (w, b, layer.k, layer.stride, layer.relu)

    sources = data.load_sources(args.data)
    os.makedirs(args.splits_dir, exist_ok=True)
    for name, s in sources.items():
        with open(os.path.join(args.splits_dir, f"{name}_val.txt"), "w") as f:
            f.write("".join(st + "\n" for st in s["val_stems"]))
    train_pairs = sources["deepcrack"]["train"] + sources["crackforest"]["train"]

    # Check folding against the BatchNorm model on one image.
    x0 = torch.from_numpy(np.ascontiguousarray(train_pairs[0][0])).permute(2, 0, 1).float()[None] / 255.0
    with torch.no_grad():
        ref = model(x0)
        got = run_folded(folded, x0)[OUTPUT_TENSOR]
    print("fold max |diff|:", float((ref - got).abs().max()))

    # Calibration on training images (evenly spaced over both sources), and the decision threshold,
    # chosen to maximise the tolerance F1 of the float model on every second training image.
    rng = np.random.default_rng(7)
    step = max(1, len(train_pairs) // args.calib_images)
    samples = {i: [] for i in range(len(TENSOR_CHANNELS))}
    thresholds = np.linspace(-1.0, 5.0, 13)
    totals = {float(t): [0, 0, 0, 0] for t in thresholds}
    with torch.no_grad():
        for idx, (img, mask) in enumerate(train_pairs):
            x = torch.from_numpy(np.ascontiguousarray(img)).permute(2, 0, 1).float()[None] / 255.0
            t = run_folded(folded, x)
            if idx % step == 0:
                for i, v in t.items():
                    flat = v.flatten()
                    sel = torch.from_numpy(rng.integers(0, flat.numel(), 40000))
                    samples[i].append(flat[sel].numpy())
            if idx % 2 == 0:
                logit = t[OUTPUT_TENSOR][0, 0]
                truth = torch.from_numpy(mask)
                near_truth = metrics.dilate(truth)
                for thr in totals:
                    pred = metrics.full_res_decision(logit, thr, *mask.shape)
                    c = (int(pred.sum()), int((pred & near_truth).sum()), int(truth.sum()),
                         int((truth & metrics.dilate(pred)).sum()))
                    for j in range(4):
                        totals[thr][j] += c[j]
    scores = {thr: metrics.f1(v) for thr, v in totals.items()}
    best_thr = max(scores, key=lambda k: scores[k][0])
    print(f"threshold logit {best_thr:.2f}: training F1 {scores[best_thr][0]:.4f} "
          f"P {scores[best_thr][1]:.4f} R {scores[best_thr][2]:.4f}")

    group = quant_groups()
    ranges = {}
    for i in range(len(TENSOR_CHANNELS)):
        v = np.concatenate(samples[i])
        lo, hi = float(np.quantile(v, 1e-5)), float(np.quantile(v, 1 - 1e-5))
        g = group[i]
        a, b = ranges.get(g, (0.0, 0.0))
        ranges[g] = (min(a, lo, 0.0), max(b, hi, 0.0))
    qparams = []
    for i in range(len(TENSOR_CHANNELS)):
        if i == 0:
            qparams.append((1.0 / 255.0, -128))
            continue
        lo, hi = ranges[group[i]]
        scale = (hi - lo) / 255.0 if hi > lo else 1.0
        zp = int(round(-128 - lo / scale))
        qparams.append((float(np.float32(scale)), max(-128, min(127, zp))))
    for i, (s, z) in enumerate(qparams):
        print(f"t{i}: C {TENSOR_CHANNELS[i]} down {TENSOR_DOWN[i]} scale {s:.6g} zp {z}")

    body = bytearray()
    for i, (s, z) in enumerate(qparams):
        body += struct.pack("<HHfi", TENSOR_CHANNELS[i], TENSOR_DOWN[i], s, z)
    params = 0
    for kind, name, ins, out in GRAPH:
        in1 = ins[1] if len(ins) > 1 else 0xFFFF
        if kind != "conv":
            body += struct.pack("<BBBBHHHHHH", KIND[kind], 0, 0, 0, ins[0], in1, out, 0, 0, 0)
            continue
        w, b, k, s, relu = folded[name]
        wn = w.permute(0, 2, 3, 1).contiguous().numpy().astype(np.float32)  # [cout][ky][kx][cin]
        bn = b.numpy().astype(np.float32)
        cout, cin = wn.shape[0], wn.shape[3]
        params += wn.size + bn.size
        s_in, _ = qparams[ins[0]]
        s_out, _ = qparams[out]
        amax = np.abs(wn.reshape(cout, -1)).max(axis=1).astype(np.float64)
        s_w = np.where(amax > 0, amax / 127.0, 1.0)
        wq = np.clip(np.round(wn.astype(np.float64) / s_w[:, None, None, None]), -127, 127).astype(np.int8)
        bq = np.round(bn.astype(np.float64) / (s_in * s_w)).astype(np.int64)
        if np.abs(bq).max() >= 2 ** 31:
            raise SystemExit(f"{name}: bias does not fit int32")
        mult, shift = zip(*(quantize_multiplier(s_in * sw / s_out) for sw in s_w))
        body += struct.pack("<BBBBHHHHHH", KIND["conv"], k, s, 1 if relu else 0, ins[0], 0xFFFF, out, cin, cout, 0)
        body += wq.tobytes()
        body += bq.astype("<i4").tobytes()
        body += np.array(mult, dtype="<i4").tobytes()
        body += np.array(shift, dtype=np.int8).tobytes()
        body += s_w.astype("<f4").tobytes()
        body += wn.astype("<f4").tobytes()
        body += bn.astype("<f4").tobytes()
        print(f"{name}: {cin}->{cout} k{k} s{s} relu {relu} shift {min(shift)}..{max(shift)}")
    n_tensors, n_ops = len(TENSOR_CHANNELS), len(GRAPH)
    total = HEADER_BYTES + len(body) + 4
    header = MAGIC + struct.pack("<HHIHHHHHHfII", VERSION, HEADER_BYTES, total, n_tensors, n_ops, 0, OUTPUT_TENSOR,
                                 3, max(TENSOR_DOWN), best_thr, params, 0)
    assert len(header) == HEADER_BYTES
    blob = header + bytes(body)
    blob += struct.pack("<I", zlib.crc32(blob) & 0xFFFFFFFF)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "wb") as f:
        f.write(blob)
    print(f"wrote {args.out}: {len(blob)} bytes, {params} parameters, crc32 {zlib.crc32(blob[:-4]) & 0xFFFFFFFF:08x}")


if __name__ == "__main__":
    main()
