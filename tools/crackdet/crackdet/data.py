"""Crack data: the two sources on disk, the fixed validation split, procedural cracks, augmentation.

The data stays in /work/shared/data/cracks (research-only terms); nothing here copies it.
"""
import math
import os
import random

import numpy as np
from PIL import Image, ImageFilter

SPLIT_SEED = 20240611
VAL_FRACTION = 0.2

# (name, image folder, mask folder, image suffix) relative to the data root.
SOURCES = (
    ("deepcrack", "deepcrack/train_img", "deepcrack/train_lab", ".jpg"),
    ("crackforest", "crackforest/image", "crackforest/mask_png", ".jpg"),
)


def stems(root, image_dir, suffix):
    return sorted(f[: -len(suffix)] for f in os.listdir(os.path.join(root, image_dir)) if f.endswith(suffix))


def split(all_stems):
    """Fixed seeded 20 % of each source for validation; the rest trains."""
    rng = random.Random(SPLIT_SEED)
    n_val = int(round(VAL_FRACTION * len(all_stems)))
    val = set(rng.sample(all_stems, n_val))
    return [s for s in all_stems if s not in val], sorted(val)


def load_pair(root, image_dir, mask_dir, suffix, stem):
    img = np.asarray(Image.open(os.path.join(root, image_dir, stem + suffix)).convert("RGB"), dtype=np.uint8)
    mask = np.asarray(Image.open(os.path.join(root, mask_dir, stem + ".png")).convert("L"), dtype=np.uint8) > 127
    return img, mask


def load_sources(root):
    """{name: {"train": [(img, mask)], "val": [...], "train_stems": [...], "val_stems": [...]}}"""
    out = {}
    for name, image_dir, mask_dir, suffix in SOURCES:
        tr, va = split(stems(root, image_dir, suffix))
        out[name] = {
            "train_stems": tr,
            "val_stems": va,
            "train": [load_pair(root, image_dir, mask_dir, suffix, s) for s in tr],
            "val": [load_pair(root, image_dir, mask_dir, suffix, s) for s in va],
        }
    return out


# ---------------------------------------------------------------------------------------------
# Procedural cracks on concrete-like textures.

def _value_noise(rng, h, w, cell):
    gh, gw = h // cell + 2, w // cell + 2
    grid = rng.random((gh, gw)).astype(np.float32)
    img = Image.fromarray((grid * 255).astype(np.uint8)).resize((gw * cell, gh * cell), Image.BICUBIC)
    return np.asarray(img, dtype=np.float32)[:h, :w] / 255.0


def synthetic(rng, size):
    """One size×size concrete-like RGB texture with 1-3 random-walk cracks and its mask."""
    h = w = size
    base = np.zeros((h, w), np.float32)
    amp = 1.0
    for cell in (48, 16, 6, 2):
        base += amp * (_value_noise(rng, h, w, cell) - 0.5)
        amp *= 0.6
    base += rng.normal(0, 0.08, (h, w)).astype(np.float32)  # aggregate grain
    grey = 0.35 + 0.35 * rng.random()
    lum = grey + (0.12 + 0.1 * rng.random()) * base
    # occasional pores / stains
    for _ in range(rng.integers(0, 30)):
        cy, cx, r = rng.integers(0, h), rng.integers(0, w), rng.uniform(0.5, 2.5)
        yy, xx = np.ogrid[:h, :w]
        lum[(yy - cy) ** 2 + (xx - cx) ** 2 <= r * r] *= rng.uniform(0.5, 0.9)
    crack = Image.new("L", (w, h), 0)
    from PIL import ImageDraw
    draw = ImageDraw.Draw(crack)
    for _ in range(rng.integers(1, 4)):
        x, y = rng.uniform(0, w), rng.uniform(0, h)
        ang = rng.uniform(0, 2 * math.pi)
        width = rng.uniform(1.0, 4.5)
        pts = [(x, y)]
        for _ in range(rng.integers(20, 80)):
            ang += rng.normal(0, 0.35)
            step = rng.uniform(2, 6)
            x += step * math.cos(ang)
            y += step * math.sin(ang)
            pts.append((x, y))
            width = float(np.clip(width + rng.normal(0, 0.3), 1.0, 5.0))
            draw.line(pts[-2:], fill=255, width=int(round(width)))
            if rng.random() < 0.03:  # branch
                bx, by, ba = x, y, ang + rng.choice((-1, 1)) * rng.uniform(0.5, 1.2)
                for _ in range(rng.integers(5, 25)):
                    ba += rng.normal(0, 0.3)
                    nx, ny = bx + 3 * math.cos(ba), by + 3 * math.sin(ba)
                    draw.line([(bx, by), (nx, ny)], fill=255, width=max(1, int(width * 0.6)))
                    bx, by = nx, ny
    cmask = np.asarray(crack, dtype=np.float32) / 255.0
    soft = np.asarray(crack.filter(ImageFilter.GaussianBlur(0.7)), dtype=np.float32) / 255.0
    depth = rng.uniform(0.35, 0.8)
    lum = lum * (1 - depth * soft)
    tint = np.array([1.0, 1.0, 1.0]) + rng.normal(0, 0.05, 3)
    rgb = np.clip(lum[..., None] * tint[None, None, :] * 255, 0, 255).astype(np.uint8)
    return rgb, cmask > 0.5


# ---------------------------------------------------------------------------------------------
# Augmentation: scale, rotation, flip, colour, blur, noise; crops centred on cracks most of the time.

def augment_crop(rng, img, mask, size, crack_bias=0.7):
    h, w = mask.shape
    scale = math.exp(rng.uniform(math.log(0.7), math.log(1.4)))
    theta = rng.uniform(0, 2 * math.pi) if rng.random() < 0.7 else rng.integers(0, 4) * math.pi / 2
    if rng.random() < crack_bias and mask.any():
        ys, xs = np.nonzero(mask)
        i = rng.integers(0, len(ys))
        cy, cx = ys[i] + rng.uniform(-size / 3, size / 3) / scale, xs[i] + rng.uniform(-size / 3, size / 3) / scale
    else:
        cy, cx = rng.uniform(0, h), rng.uniform(0, w)
    # Output pixel (u, v) -> source (x, y) = centre + R(theta) * ((u, v) - size/2) / scale
    c, s = math.cos(theta) / scale, math.sin(theta) / scale
    flip = -1.0 if rng.random() < 0.5 else 1.0
    a, b = c * flip, -s
    d, e = s * flip, c
    half = size / 2
    coeffs = (a, b, cx - a * half - b * half, d, e, cy - d * half - e * half)
    pim = Image.fromarray(img).transform((size, size), Image.AFFINE, coeffs, Image.BILINEAR,
                                         fillcolor=tuple(int(v) for v in img.reshape(-1, 3).mean(0)))
    pm = Image.fromarray(mask.astype(np.uint8) * 255).transform((size, size), Image.AFFINE, coeffs, Image.BILINEAR)
    if rng.random() < 0.3:
        pim = pim.filter(ImageFilter.GaussianBlur(rng.uniform(0.3, 1.3)))
    x = np.asarray(pim, dtype=np.float32)
    m = np.asarray(pm, dtype=np.uint8) > 100
    # colour: grey-world gains, brightness, contrast, occasional desaturation
    x = x * (1 + rng.normal(0, 0.08, 3))[None, None, :]
    mean = x.mean()
    x = (x - mean) * rng.uniform(0.7, 1.3) + mean * rng.uniform(0.75, 1.25)
    if rng.random() < 0.2:
        x = np.repeat(x.mean(axis=2, keepdims=True), 3, axis=2)
    if rng.random() < 0.5:
        x = x + rng.normal(0, rng.uniform(1, 8), x.shape)
    return np.clip(x, 0, 255).astype(np.uint8), m
