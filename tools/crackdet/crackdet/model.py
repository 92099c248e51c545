"""The crack network: a light U-Net, three stride-2 stages, output logits at half resolution.

The graph is also written out op by op (export.py); core/vision runs exactly that list:
  t0 input RGB (1/1)
  L0 conv3x3 s2  3->16 relu  -> t1 (1/2)  skip A
  L1 conv3x3 s2 16->32 relu  -> t2 (1/4)  skip B
  L2 conv3x3 s2 32->48 relu  -> t3 (1/8)
  L3 conv3x3 s1 48->48 relu  -> t4 (1/8)
  up2 t4 -> t5 (1/4); concat(t5, t2) -> t6 (80 ch)
  L4 conv1x1 80->32 relu     -> t7 (1/4)
  L5 conv3x3 32->32 relu     -> t8 (1/4)
  up2 t8 -> t9 (1/2); concat(t9, t1) -> t10 (48 ch)
  L6 conv1x1 48->16 relu     -> t11 (1/2)
  L7 conv3x3 16->8 relu      -> t12 (1/2)
  L8 conv1x1 8->1            -> t13 (1/2) crack logit
"""
import torch
import torch.nn as nn
import torch.nn.functional as F


class ConvBnRelu(nn.Module):
    def __init__(self, cin, cout, k, stride, relu=True, bn=True):
        super().__init__()
        self.conv = nn.Conv2d(cin, cout, k, stride, padding=k // 2, bias=not bn)
        self.bn = nn.BatchNorm2d(cout) if bn else None
        self.relu = relu
        self.k, self.stride = k, stride

    def forward(self, x):
        x = self.conv(x)
        if self.bn is not None:
            x = self.bn(x)
        return F.relu(x) if self.relu else x


class CrackNet(nn.Module):
    def __init__(self):
        super().__init__()
        self.l0 = ConvBnRelu(3, 16, 3, 2)
        self.l1 = ConvBnRelu(16, 32, 3, 2)
        self.l2 = ConvBnRelu(32, 48, 3, 2)
        self.l3 = ConvBnRelu(48, 48, 3, 1)
        self.l4 = ConvBnRelu(80, 32, 1, 1)
        self.l5 = ConvBnRelu(32, 32, 3, 1)
        self.l6 = ConvBnRelu(48, 16, 1, 1)
        self.l7 = ConvBnRelu(16, 8, 3, 1)
        self.l8 = ConvBnRelu(8, 1, 1, 1, relu=False, bn=False)

    def forward(self, x, taps=None):
        """x: N×3×H×W in [0, 1]. Returns N×1×H/2×W/2 logits. taps (dict) collects every tensor."""
        t = {0: x}
        t[1] = self.l0(t[0])
        t[2] = self.l1(t[1])
        t[3] = self.l2(t[2])
        t[4] = self.l3(t[3])
        t[5] = F.interpolate(t[4], scale_factor=2, mode="nearest")
        t[6] = torch.cat([t[5], t[2]], 1)
        t[7] = self.l4(t[6])
        t[8] = self.l5(t[7])
        t[9] = F.interpolate(t[8], scale_factor=2, mode="nearest")
        t[10] = torch.cat([t[9], t[1]], 1)
        t[11] = self.l6(t[10])
        t[12] = self.l7(t[11])
        t[13] = self.l8(t[12])
        if taps is not None:
            taps.update(t)
        return t[13]


# Op list: (kind, layer attribute or None, inputs, output). Tensor 0 is the input, 13 the output.
GRAPH = (
    ("conv", "l0", (0,), 1),
    ("conv", "l1", (1,), 2),
    ("conv", "l2", (2,), 3),
    ("conv", "l3", (3,), 4),
    ("up2", None, (4,), 5),
    ("concat", None, (5, 2), 6),
    ("conv", "l4", (6,), 7),
    ("conv", "l5", (7,), 8),
    ("up2", None, (8,), 9),
    ("concat", None, (9, 1), 10),
    ("conv", "l6", (10,), 11),
    ("conv", "l7", (11,), 12),
    ("conv", "l8", (12,), 13),
)
TENSOR_CHANNELS = (3, 16, 32, 48, 48, 48, 80, 32, 32, 32, 48, 16, 8, 1)
TENSOR_DOWN = (1, 2, 4, 8, 8, 4, 4, 4, 4, 2, 2, 2, 2, 2)
OUTPUT_TENSOR = 13
