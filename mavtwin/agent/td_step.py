"""The TD loss's gradient for the Q-network's MLP, derived by hand, for ``precision='bf16'``.

Why by hand: at batch 256 on a 256-wide MLP, one thread, autograd's gradient step spends
more time in its per-op bookkeeping and elementwise kernels than in the matrix products.
And a Q-learning loss reads only the taken action's output (joint head: 1 of 4^M per
sample). So the online network's last layer is evaluated on those rows alone, and no full
output matrix is formed, forwards or backwards. The 256-wide product (hidden layer to
hidden layer) runs in the chosen dtype: bfloat16 on CPUs with AMX is ~4x fp32's speed.

Denormal floats are flushed to zero during these steps (``flush_denormals``): Adam's
moments of rarely taken actions decay into them, and x86 computes on them ~100x slower.

What stays fp32: the parameters, Adam's moments, the first and last layers, the loss, and
the bias and weight gradients (products accumulate in fp32 and are stored so). The TD
targets come from a copy of the target network with the same two products in bfloat16
(``LowPrecisionTarget``).

``td_grads`` in float32 is the same gradient as autograd's up to rounding order; a test
checks both dtypes against autograd.
"""

from __future__ import annotations

import contextlib
import copy

import torch
from torch import nn

from mavtwin.agent.qnet import QNet


def _mlp_params(qnet: QNet) -> list[torch.Tensor]:
    """[W1, b1, W2, b2, W3, b3] of ``Linear, ReLU, Linear, ReLU, Linear``."""
    return [p for i in (0, 2, 4) for p in (qnet.net[i].weight, qnet.net[i].bias)]


def taken_columns(qnet: QNet, headings: torch.Tensor) -> torch.Tensor:
    """The output columns a sample's loss reads, (B, C): the joint action's one column, or
    each UAV's heading in its own 4-way branch."""
    if qnet.head == "joint":
        return (headings * qnet._pow).sum(-1, keepdim=True)
    return headings + 4 * torch.arange(qnet.m)


def td_grads(qnet: QNet, x: torch.Tensor, cols: torch.Tensor, y: torch.Tensor, mean_branches: bool,
             dtype: torch.dtype = torch.bfloat16) -> float:
    """Sets each parameter's ``.grad`` to d(Huber(pred, y).mean())/d(param); returns the loss.

    ``x`` (B, D) are the network's inputs, ``cols`` (B, C) from ``taken_columns``. ``pred``
    is the taken columns' values (B, C), their mean over C when ``mean_branches`` (the
    factored head's Q of a joint action), reshaped to ``y``'s shape ((B,) or (B, C))."""
    W1, b1, W2, b2, W3, b3 = _mlp_params(qnet)
    with torch.no_grad():
        # the first layer has D inputs (2M to 4M + 1): a small product, kept fp32
        a1 = torch.addmm(b1, x, W1.t())
        h1 = a1.relu()
        h1l, w2 = h1.to(dtype), W2.to(dtype)
        h2 = (h1l @ w2.t()).add_(b2.to(dtype)).relu_().float()
        w3 = W3[cols]  # (B, C, H): the taken rows only
        pred = (h2[:, None, :] * w3).sum(-1) + b3[cols]
        n, c = pred.shape
        pred = pred.mean(-1) if mean_branches else pred.reshape(y.shape)
        d = pred - y
        ad = d.abs()
        loss = torch.where(ad < 1, 0.5 * d * d, ad - 0.5).mean()  # smooth_l1_loss, beta 1
        g = d.clamp(-1, 1) / d.numel()
        gc = (g[:, None] / c).expand(n, c) if mean_branches else g.reshape(n, c)
        flat = cols.reshape(-1)
        W3.grad = torch.zeros_like(W3).index_add_(0, flat, (gc[..., None] * h2[:, None, :]).reshape(n * c, -1))
        b3.grad = torch.zeros_like(b3).index_add_(0, flat, gc.reshape(-1))
        # ReLU's gradient masks by the layer's output: h > 0 exactly where its input was
        dh2 = torch.ops.aten.threshold_backward((gc[..., None] * w3).sum(1), h2, 0)
        b2.grad = dh2.sum(0)
        dh2l = dh2.to(dtype)
        W2.grad = (dh2l.t() @ h1l).float()
        dh1 = torch.ops.aten.threshold_backward((dh2l @ w2).float(), h1, 0)
        b1.grad = dh1.sum(0)
        W1.grad = dh1.t() @ x
    return float(loss)


class _LowMLP(nn.Module):
    """The target's ``Linear, ReLU, Linear, ReLU, Linear`` with the two 256-wide products in
    ``dtype``: the first layer (a few inputs) and the output stay fp32, so the max over
    actions reduces fp32 values (torch's bfloat16 ``amax`` is ~2x slower here). A product
    then its bias in place: bfloat16 ``addmm`` is ~1.4x slower than the two here."""

    def __init__(self, dtype: torch.dtype, *params: torch.Tensor) -> None:
        super().__init__()
        self.dtype = dtype
        for name, p, dt in zip(("w1", "b1", "w2", "b2", "w3", "b3"), params, (None, None, dtype, dtype, dtype, None)):
            self.register_buffer(name, p.detach().to(dt or p.dtype, copy=True))

    def load(self, *params: torch.Tensor) -> None:
        for mine, p in zip(self.buffers(), params):
            mine.copy_(p)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = torch.addmm(self.b1, x, self.w1.t()).relu_().to(self.dtype)
        h = (h @ self.w2.t()).add_(self.b2).relu_()
        return (h @ self.w3.t()).float().add_(self.b3)


class LowPrecisionTarget:
    """The target network for the TD targets with its 256-wide products in ``dtype``, a copy
    refreshed whenever the target network is (``sync``): cast once per copy, not once per
    gradient step. ``net`` is a QNet, so the heads' max and double-DQN logic are its own."""

    def __init__(self, target: QNet, dtype: torch.dtype) -> None:
        self.net = copy.deepcopy(target)
        self.net.net = _LowMLP(dtype, *_mlp_params(target))

    def sync(self, target: QNet) -> None:
        with torch.no_grad():
            self.net.net.load(*_mlp_params(target))


@contextlib.contextmanager
def flush_denormals():
    """Denormals flushed to zero for the block (this thread), then not: torch has no getter
    for the flag, and it is off by default."""
    torch.set_flush_denormal(True)
    try:
        yield
    finally:
        torch.set_flush_denormal(False)


def bf16_is_fast() -> bool:
    """Whether this CPU multiplies bfloat16 natively (AVX512-BF16 or AMX), where the bf16 step
    pays (1.6x the fp32 one on a 2-core AMD EPYC with AVX512-BF16, docs/speed.md); elsewhere
    it is slower than fp32."""
    try:
        with open("/proc/cpuinfo") as f:
            flags = next((ln for ln in f if ln.startswith("flags")), "").split()
    except OSError:
        return False
    return "avx512_bf16" in flags or "amx_bf16" in flags


def resolve_precision(precision: str) -> str:
    """'auto' -> 'bf16' where it is fast on this CPU, else 'fp32'; anything else as it is."""
    return ("bf16" if bf16_is_fast() else "fp32") if precision == "auto" else precision
