#!/usr/bin/python3
"""Train the crack network on DeepCrack + CrackForest (training splits) + procedural cracks.

Seeded and reproducible for a given PyTorch build and thread count. Writes a float checkpoint;
export.py folds BatchNorm, quantizes and writes the .gcm model file.

  nice -n 10 /usr/bin/python3 tools/crackdet/train.py --data /work/shared/data/cracks \
      --out build/crackdet/crackdet-v1.pt
"""
import argparse
import math
import os
import sys
import time

import numpy as np
import torch
import torch.nn.functional as F

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from crackdet import data, metrics  # noqa: E402
from crackdet.model import CrackNet  # noqa: E402


def batch(rng, sources, n, size, p_synth):
    xs, ms = [], []
    for _ in range(n):
        u = rng.random()
        if u < p_synth:
            img, mask = data.synthetic(rng, size + 32)
        else:
            pool = sources["deepcrack"]["train"] if u < p_synth + (1 - p_synth) * 0.62 else sources["crackforest"]["train"]
            img, mask = pool[rng.integers(0, len(pool))]
        x, m = data.augment_crop(rng, img, mask, size)
        xs.append(x)
        ms.append(m)
    x = torch.from_numpy(np.stack(xs)).permute(0, 3, 1, 2).float() / 255.0
    m = torch.from_numpy(np.stack(ms)).float()[:, None]
    return x, m


def loss_fn(logits, mask_full, pos_weight):
    # Half-resolution target: crack if any pixel of the 2×2 block is crack.
    target = F.max_pool2d(mask_full, 2)
    bce = F.binary_cross_entropy_with_logits(logits, target, pos_weight=torch.tensor(pos_weight))
    p = torch.sigmoid(logits)
    inter = (p * target).sum((1, 2, 3))
    dice = 1 - (2 * inter + 1) / (p.sum((1, 2, 3)) + target.sum((1, 2, 3)) + 1)
    return bce + dice.mean()


@torch.no_grad()
def evaluate(model, pairs, thresholds):
    model.eval()
    totals = {t: [0, 0, 0, 0] for t in thresholds}
    for img, mask in pairs:
        x = torch.from_numpy(img).permute(2, 0, 1).float()[None] / 255.0
        logit = model(x)[0, 0]
        truth = torch.from_numpy(mask)
        for t in thresholds:
            pred = metrics.full_res_decision(logit, math.log(t / (1 - t)), *mask.shape)
            for i, c in enumerate(metrics.counts(pred, truth)):
                totals[t][i] += c
    model.train()
    return {t: metrics.f1(v) for t, v in totals.items()}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", default="/work/shared/data/cracks")
    ap.add_argument("--out", required=True)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--iters", type=int, default=4000)
    ap.add_argument("--batch", type=int, default=12)
    ap.add_argument("--crop", type=int, default=192)
    ap.add_argument("--lr", type=float, default=3e-3)
    ap.add_argument("--p-synth", type=float, default=0.2)
    ap.add_argument("--pos-weight", type=float, default=3.0)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--eval-every", type=int, default=1000)
    args = ap.parse_args()

    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    sources = data.load_sources(args.data)
    for name, s in sources.items():
        print(f"{name}: {len(s['train'])} train, {len(s['val'])} val", flush=True)

    model = CrackNet().to(memory_format=torch.channels_last)
    print("parameters:", sum(p.numel() for p in model.parameters()), flush=True)
    opt = torch.optim.AdamW(model.parameters(), lr=args.lr, weight_decay=1e-4)
    warm = 100
    sched = torch.optim.lr_scheduler.LambdaLR(
        opt, lambda i: min(1.0, (i + 1) / warm) * 0.5 * (1 + math.cos(math.pi * min(i, args.iters) / args.iters)))
    t0 = time.time()
    running = 0.0
    for it in range(1, args.iters + 1):
        x, m = batch(rng, sources, args.batch, args.crop, args.p_synth)
        loss = loss_fn(model(x.contiguous(memory_format=torch.channels_last)), m, args.pos_weight)
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        running = 0.98 * running + 0.02 * loss.item() if it > 1 else loss.item()
        if it % 50 == 0:
            print(f"it {it} loss {running:.4f} lr {sched.get_last_lr()[0]:.5f} {time.time() - t0:.0f}s", flush=True)
        if it % args.eval_every == 0 or it == args.iters:
            # Training images only choose anything; the validation figures are reported, not used.
            tr = evaluate(model, sources["deepcrack"]["train"][::6] + sources["crackforest"]["train"][::4],
                          (0.3, 0.4, 0.5, 0.6, 0.7))
            va = evaluate(model, sources["deepcrack"]["val"] + sources["crackforest"]["val"], (0.5,))
            print(f"it {it} train-subset F1 " + " ".join(f"t{t}:{v[0]:.3f}" for t, v in tr.items())
                  + f" | val F1@0.5 {va[0.5][0]:.3f} P {va[0.5][1]:.3f} R {va[0.5][2]:.3f}", flush=True)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    torch.save({"model": model.state_dict(), "args": vars(args)}, args.out)
    print("wrote", args.out, f"{time.time() - t0:.0f}s", flush=True)


if __name__ == "__main__":
    main()
