"""Pixel F1 with a 2-pixel tolerance, the same definition as gatsbi-bench vision.

A predicted crack pixel is correct when a true crack pixel lies within Euclidean distance 2
(the 13-pixel disk); a true crack pixel is found when a predicted one lies within distance 2.
Counts are summed over the whole set before dividing (one fixed threshold for all images).
"""
import torch
import torch.nn.functional as F

_DISK = torch.tensor([[1.0 if dx * dx + dy * dy <= 4 else 0.0 for dx in range(-2, 3)] for dy in range(-2, 3)])


def dilate(mask):
    """mask: H×W bool tensor -> bool tensor dilated by the radius-2 disk."""
    m = mask.float()[None, None]
    return F.conv2d(m, _DISK[None, None], padding=2)[0, 0] > 0


def counts(pred, truth):
    """(pred pixels, pred pixels near truth, truth pixels, truth pixels near pred)."""
    return (int(pred.sum()), int((pred & dilate(truth)).sum()), int(truth.sum()), int((truth & dilate(pred)).sum()))


def f1(total):
    np_, tp_p, nt, tp_r = total
    p = tp_p / np_ if np_ else 0.0
    r = tp_r / nt if nt else 0.0
    return (2 * p * r / (p + r) if p + r > 0 else 0.0), p, r


def full_res_decision(logits_half, threshold_logit, h, w):
    """Half-resolution logits (h/2 × w/2) -> full-resolution bool map (nearest, as core/vision)."""
    d = logits_half >= threshold_logit
    return d.repeat_interleave(2, 0).repeat_interleave(2, 1)[:h, :w]
