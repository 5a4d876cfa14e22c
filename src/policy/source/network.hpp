#pragma once

// Internal: the learned policy's network, as data: its TorchScript source and
// the constants saved with it. LibTorch compiles it (torch/torch_policy.cpp);
// the trained-policy cache keys on it (network_fingerprint) without LibTorch.

namespace armada::policy {

inline constexpr int format_version = 1;
inline constexpr const char* metadata_file = "armada.json";
// The loss adds this x the squared error of the heaviest mode's mean (what a
// robot executes) to the mixture's negative log-likelihood: the likelihood
// alone rewards sharpening the near-binary gripper dimensions and leaves the
// displacements at the data's mean. Measured in docs/policy.md.
inline constexpr double regression_weight = 30.0;

// The network, in TorchScript: compiled by LibTorch at create(), saved with
// the weights. Log-spreads are floored at -2.3 (0.1 of the data's spread). Images enter as [B, H, W, 3] uint8 RGB (the
// ReplayBuffer's rows), proprioception as [B, 10] (tcp xyz, rot6d, gripper); chunk values are per-step (dx, dy, dz) in
// metres and the gripper command.
inline constexpr const char* network_source = R"JIT(
def preprocess(self, image: Tensor) -> Tensor:
    x = image.permute(0, 3, 1, 2).float() / 255.0
    x = torch.adaptive_avg_pool2d(x, [self.image_size, self.image_size])
    return x - 0.5

def camera_features(self, x: Tensor, w1: Tensor, b1: Tensor, w2: Tensor, b2: Tensor, w3: Tensor, b3: Tensor, log_temperature: Tensor) -> Tensor:
    h = torch.relu(torch.conv2d(x, w1, b1, [2, 2], [2, 2]))
    h = torch.relu(torch.conv2d(h, w2, b2, [2, 2], [1, 1]))
    h = torch.conv2d(h, w3, b3, [1, 1], [1, 1])
    b = h.size(0)
    c = h.size(1)
    rows = h.size(2)
    cols = h.size(3)
    attention = torch.softmax(h.reshape(b, c, rows * cols) * torch.exp(-log_temperature), 2)
    ys = torch.linspace(-1.0, 1.0, rows).reshape(rows, 1).expand(rows, cols).reshape(rows * cols)
    xs = torch.linspace(-1.0, 1.0, cols).reshape(1, cols).expand(rows, cols).reshape(rows * cols)
    keypoints = torch.cat([torch.sum(attention * xs, 2), torch.sum(attention * ys, 2)], 1)
    return torch.cat([keypoints, torch.mean(torch.relu(h), [2, 3])], 1)

def encode_preprocessed(self, side: Tensor, wrist: Tensor, proprio: Tensor) -> Tensor:
    fs = self.camera_features(side, self.side_w1, self.side_b1, self.side_w2, self.side_b2, self.side_w3, self.side_b3, self.side_log_temperature)
    fw = self.camera_features(wrist, self.wrist_w1, self.wrist_b1, self.wrist_w2, self.wrist_b2, self.wrist_w3, self.wrist_b3, self.wrist_log_temperature)
    p = (proprio - self.proprio_mean) / self.proprio_std
    h = torch.relu(torch.matmul(torch.cat([fs, fw, p], 1), self.trunk_w1.t()) + self.trunk_b1)
    return torch.matmul(h, self.trunk_w2.t()) + self.trunk_b2

def encode(self, side: Tensor, wrist: Tensor, proprio: Tensor) -> Tensor:
    return self.encode_preprocessed(self.preprocess(side), self.preprocess(wrist), proprio)

def head(self, latent: Tensor) -> Tuple[Tensor, Tensor, Tensor]:
    h = torch.relu(torch.matmul(latent, self.head_w1.t()) + self.head_b1)
    h = torch.relu(torch.matmul(h, self.head_w2.t()) + self.head_b2)
    out = torch.matmul(h, self.head_w3.t()) + self.head_b3
    b = latent.size(0)
    k = self.modes
    d = self.horizon * 4
    log_weights = torch.log_softmax(out[:, 0:k], 1)
    means = out[:, k:k + k * d].reshape(b, k, d)
    log_stds = torch.clamp(out[:, k + k * d:k + 2 * k * d].reshape(b, k, d), -2.3, 2.0)
    return log_weights, means, log_stds

def loss(self, latent: Tensor, chunk: Tensor) -> Tensor:
    b = latent.size(0)
    target = ((chunk - self.action_offset) / self.action_scale).reshape(b, 1, self.horizon * 4)
    log_weights, means, log_stds = self.head(latent)
    z = (target - means) * torch.exp(-log_stds)
    log_prob = -0.5 * torch.sum(z * z, 2) - torch.sum(log_stds, 2) - 0.9189385332 * self.horizon * 4
    nll = -torch.logsumexp(log_weights + log_prob, 1)
    best = torch.argmax(log_weights, 1).reshape(b, 1, 1).expand(b, 1, self.horizon * 4)
    error = torch.gather(means, 1, best) - target
    return nll + self.regression_weight * torch.mean(error * error, [1, 2])

def decode(self, latent: Tensor) -> Tuple[Tensor, Tensor, Tensor]:
    log_weights, means, log_stds = self.head(latent)
    b = latent.size(0)
    mean = means.reshape(b, self.modes, self.horizon, 4) * self.action_scale + self.action_offset
    std = torch.exp(log_stds).reshape(b, self.modes, self.horizon, 4) * self.action_scale
    return log_weights, mean, std

def sample(self, latent: Tensor, n: int) -> Tensor:
    log_weights, mean, std = self.decode(latent)
    b = latent.size(0)
    pick = torch.multinomial(torch.exp(log_weights), n, True).reshape(b, n, 1, 1).expand(b, n, self.horizon, 4)
    m = torch.gather(mean, 1, pick)
    return m + torch.gather(std, 1, pick) * torch.randn_like(m)

def forward(self, side: Tensor, wrist: Tensor, proprio: Tensor) -> Tensor:
    log_weights, mean, std = self.decode(self.encode(side, wrist, proprio))
    b = side.size(0)
    best = torch.argmax(log_weights, 1).reshape(b, 1, 1, 1).expand(b, 1, self.horizon, 4)
    return torch.gather(mean, 1, best).reshape(b, self.horizon, 4)
)JIT";

}  // namespace armada::policy
