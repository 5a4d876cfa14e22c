#!/usr/bin/python3
"""How much the fast path's 2-byte storage moves lambda (docs/float.md).

On a trajectory-like expert and rollout (float_bench's construction, L = 500,
d = 64, eps = 0.05), solves the partial problem with Sinkhorn to 1e-13 on the
exact kernel, on the kernel rounded to bfloat16, and on that with the cost
rounded to 16-bit fixed point (steps of 2/65535), and prints |delta lambda|.
"""
import numpy as np

L, D, EPS = 500, 64, 0.05
rng = np.random.default_rng(1)
base = np.cumsum(np.vstack([rng.normal(size=(1, D)), 0.3 * rng.normal(size=(L - 1, D))]), 0)
expert = base + 0.2 * rng.normal(size=(L, D))
drift = rng.normal(size=D)
rollout = np.array([base[t] + 0.2 * rng.normal(size=D) + 1.5 * t / L * drift for t in range(L)])


def unit(x):
    return x / np.linalg.norm(x, axis=1, keepdims=True)


def bfloat16(x):
    bits = x.astype(np.float32).view(np.uint32).astype(np.uint64)
    bits = ((bits + 0x7FFF + ((bits >> 16) & 1)) >> 16) << 16
    return bits.astype(np.uint32).view(np.float32).astype(np.float64)


def fixed16(c):
    return np.round(c / 2 * 65535) * 2 / 65535


def plan(kernel, a, b):
    u = np.ones(len(a))
    for _ in range(20000):
        v = b / (kernel.T @ u)
        updated = a / (kernel @ v)
        if np.abs(updated / u - 1).max() < 1e-13:
            u = updated
            break
        u = updated
    return u[:, None] * kernel * v[None, :]


for t0 in (125, 250, 450):
    cost = np.clip(1 - unit(expert) @ unit(rollout[:t0]).T, 0, 2)
    with_dummy = np.hstack([cost, np.zeros((L, 1))])
    a = np.full(L, 1 / L)
    b = np.append(np.full(t0, 1 / L), (L - t0) / L)
    kernel = np.exp(-(with_dummy - with_dummy.min(0)) / EPS)  # column maxima 1
    exact = (plan(kernel, a, b)[:, :t0] * cost).sum()
    rounded = plan(bfloat16(kernel), a, b)[:, :t0]
    print(f"t0={t0}: lambda {exact:.6f}  bfloat16 kernel |dlambda| {abs((rounded * cost).sum() - exact):.1e}"
          f"  and fixed-point cost {abs((rounded * fixed16(cost)).sum() - exact):.1e}")
