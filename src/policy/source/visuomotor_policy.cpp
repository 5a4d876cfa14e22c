#include "armada/policy/visuomotor_policy.hpp"

#include <ATen/Parallel.h>
#include <fmt/format.h>
#include <torch/script.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "module.hpp"

namespace armada::policy {

namespace {

constexpr int format_version = 1;
constexpr const char* metadata_file = "armada.json";
// The loss adds this x the squared error of the heaviest mode's mean (what a
// robot executes) to the mixture's negative log-likelihood: the likelihood
// alone rewards sharpening the near-binary gripper dimensions and leaves the
// displacements at the data's mean. Measured in docs/policy.md.
constexpr double regression_weight = 30.0;

// The network, in TorchScript: compiled by LibTorch at create(), saved with
// the weights. Log-spreads are floored at -2.3 (0.1 of the data's spread). Images enter as [B, H, W, 3] uint8 RGB (the
// ReplayBuffer's rows), proprioception as [B, 10] (tcp xyz, rot6d, gripper); chunk values are per-step (dx, dy, dz) in
// metres and the gripper command.
constexpr const char* network_source = R"JIT(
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

torch::Tensor uniform(std::vector<std::int64_t> shape, std::int64_t fan_in) {
    const double bound = 1.0 / std::sqrt(static_cast<double>(fan_in));
    return torch::empty(shape).uniform_(-bound, bound);
}

void add_conv(torch::jit::Module& m, const std::string& name, std::int64_t out, std::int64_t in, std::int64_t kernel) {
    m.register_parameter(name, uniform({out, in, kernel, kernel}, in * kernel * kernel), false);
}

void add_layer(torch::jit::Module& m, const std::string& weight, const std::string& bias, std::int64_t out,
               std::int64_t in) {
    m.register_parameter(weight, uniform({out, in}, in), false);
    m.register_parameter(bias, uniform({out}, in), false);
}

torch::Tensor tensor_of(const auto& values) {
    return torch::tensor(std::vector<float>(values.begin(), values.end()));
}

Result<int> int_attribute(const torch::jit::Module& m, const char* name) {
    if (!m.hasattr(name) || !m.attr(name).isInt()) {
        return Error{fmt::format("no integer attribute '{}' (not an armada policy, see docs/policy.md)", name)};
    }
    return static_cast<int>(m.attr(name).toInt());
}

// LibTorch throws c10::Error, the TorchScript runtime std::runtime_error
// subclasses (ErrorReport, JITException), allocation std::bad_alloc.
std::string torch_message(const std::exception& error) {
    if (const auto* c10 = dynamic_cast<const c10::Error*>(&error)) return c10->what_without_backtrace();
    return error.what();
}

// Observation -> the model's inputs: [1, H, W, 3] uint8 RGB images, [1, 10] proprio.
struct Inputs {
    torch::Tensor side, wrist, proprio;
};

Result<Inputs> to_inputs(const Observation& observation) {
    Inputs inputs;
    for (auto [image, into] :
         {std::pair{&observation.side, &inputs.side}, std::pair{&observation.wrist, &inputs.wrist}}) {
        if (image->empty() || image->type() != CV_8UC3) {
            return Error{"observation: both camera images must be non-empty 8-bit, 3-channel (BGR)"};
        }
        cv::Mat rgb;
        cv::cvtColor(*image, rgb, cv::COLOR_BGR2RGB);
        *into = torch::from_blob(rgb.data, {1, rgb.rows, rgb.cols, 3}, torch::kUInt8).clone();
    }
    inputs.proprio = torch::tensor(std::vector<float>(observation.proprio.begin(), observation.proprio.end()))
                         .reshape({1, proprio_size});
    return inputs;
}

}  // namespace

Result<void> PolicyShape::check() const {
    const auto in = [](int value, int low, int high, const char* name) -> Result<void> {
        if (value < low || value > high) {
            return Error{fmt::format("{} = {}: must lie in [{}, {}]", name, value, low, high)};
        }
        return success();
    };
    for (auto r : {in(embedding_dim, 8, 1024, "embedding_dim"), in(horizon, 1, 64, "horizon"),
                   in(image_size, 16, 256, "image_size"), in(channels, 4, 256, "channels"),
                   in(hidden, 16, 4096, "hidden"), in(modes, 1, 32, "modes")}) {
        if (!r) return r;
    }
    return success();
}

ActionChunk ChunkMixture::sample(std::mt19937& rng, double temperature) const {
    std::discrete_distribution<std::size_t> pick(weights.begin(), weights.end());
    const std::size_t mode = pick(rng);
    ActionChunk chunk = means[mode];
    if (temperature > 0.0) {
        std::normal_distribution<float> noise(0.0F, 1.0F);
        for (std::size_t t = 0; t < chunk.size(); ++t) {
            for (int k = 0; k < action_size; ++k) {
                chunk[t][static_cast<std::size_t>(k)] +=
                    static_cast<float>(temperature) * stds[mode][t][static_cast<std::size_t>(k)] * noise(rng);
            }
        }
    }
    return chunk;
}

const ActionChunk& ChunkMixture::most_likely() const {
    return means[static_cast<std::size_t>(std::max_element(weights.begin(), weights.end()) - weights.begin())];
}

Result<VisuomotorPolicy> VisuomotorPolicy::create(const PolicyShape& shape, const Normalisation& normalisation,
                                                  std::uint32_t seed) {
    if (auto checked = shape.check(); !checked) {
        return checked.error();
    }
    torch::manual_seed(seed);
    torch::jit::Module m("ArmadaVisuomotorPolicy");
    const std::int64_t c = shape.channels;
    for (const std::string camera : {"side", "wrist"}) {
        add_conv(m, camera + "_w1", c / 2, 3, 5);
        m.register_parameter(camera + "_b1", torch::zeros({c / 2}), false);
        add_conv(m, camera + "_w2", c, c / 2, 3);
        m.register_parameter(camera + "_b2", torch::zeros({c}), false);
        add_conv(m, camera + "_w3", c, c, 3);
        m.register_parameter(camera + "_b3", torch::zeros({c}), false);
        m.register_parameter(camera + "_log_temperature", torch::zeros({1}), false);
    }
    const std::int64_t features = 2 * 3 * c + proprio_size;
    add_layer(m, "trunk_w1", "trunk_b1", shape.hidden, features);
    add_layer(m, "trunk_w2", "trunk_b2", shape.embedding_dim, shape.hidden);
    add_layer(m, "head_w1", "head_b1", shape.hidden, shape.embedding_dim);
    add_layer(m, "head_w2", "head_b2", shape.hidden, shape.hidden);
    const std::int64_t outputs = shape.modes * (1 + 2 * shape.horizon * action_size);
    add_layer(m, "head_w3", "head_b3", outputs, shape.hidden);
    m.register_buffer("proprio_mean", tensor_of(normalisation.proprio_mean));
    m.register_buffer("proprio_std", tensor_of(normalisation.proprio_std).clamp_min(1e-3));
    m.register_buffer("action_offset", tensor_of(normalisation.action_offset));
    m.register_buffer("action_scale", tensor_of(normalisation.action_scale).clamp_min(1e-5));
    m.register_attribute("format_version", c10::IntType::get(), format_version);
    m.register_attribute("embedding_dim", c10::IntType::get(), shape.embedding_dim);
    m.register_attribute("horizon", c10::IntType::get(), shape.horizon);
    m.register_attribute("image_size", c10::IntType::get(), shape.image_size);
    m.register_attribute("channels", c10::IntType::get(), shape.channels);
    m.register_attribute("hidden", c10::IntType::get(), shape.hidden);
    m.register_attribute("modes", c10::IntType::get(), shape.modes);
    m.register_attribute("regression_weight", c10::FloatType::get(), regression_weight);
    try {
        m.define(network_source);
    } catch (const std::exception& error) {  // c10::Error or the TorchScript compiler's ErrorReport
        return Error{fmt::format("the policy network does not compile: {}", error.what())};
    }
    VisuomotorPolicy policy;
    policy.shape_ = shape;
    policy.module_ = std::make_shared<Module>(Module{std::move(m)});
    return policy;
}

Result<VisuomotorPolicy> VisuomotorPolicy::load(const std::string& path) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) {
        return Error{fmt::format("{}: no such policy file", path)};
    }
    torch::jit::ExtraFilesMap extra{{metadata_file, ""}};
    torch::jit::Module m;
    try {
        m = torch::jit::load(path, torch::kCPU, extra);
    } catch (const std::exception& error) {
        return Error{fmt::format("{}: not a TorchScript file: {}", path, torch_message(error))};
    }
    VisuomotorPolicy policy;
    struct Field {
        const char* name;
        int* into;
    };
    auto version = int_attribute(m, "format_version");
    if (!version) return Error{fmt::format("{}: {}", path, version.error().message)};
    if (*version != format_version) {
        return Error{fmt::format("{}: policy format {} (this armada reads format {})", path, *version, format_version)};
    }
    PolicyShape& shape = policy.shape_;
    for (const Field& f : {Field{"embedding_dim", &shape.embedding_dim}, Field{"horizon", &shape.horizon},
                           Field{"image_size", &shape.image_size}, Field{"channels", &shape.channels},
                           Field{"hidden", &shape.hidden}, Field{"modes", &shape.modes}}) {
        auto value = int_attribute(m, f.name);
        if (!value) return Error{fmt::format("{}: {}", path, value.error().message)};
        *f.into = *value;
    }
    if (auto checked = shape.check(); !checked) {
        return Error{fmt::format("{}: {}", path, checked.error().message)};
    }
    for (const char* method : {"encode", "decode", "loss", "forward", "sample", "preprocess", "encode_preprocessed"}) {
        if (!m.find_method(method)) {
            return Error{fmt::format("{}: the module has no method '{}' (see docs/policy.md)", path, method)};
        }
    }
    if (!extra[metadata_file].empty()) {
        auto metadata = nlohmann::json::parse(extra[metadata_file], nullptr, false);
        if (metadata.is_discarded() || !metadata.is_object()) {
            return Error{fmt::format("{}: {} inside the file is not a JSON object", path, metadata_file)};
        }
        policy.metadata_ = std::move(metadata);
    }
    m.eval();
    policy.module_ = std::make_shared<Module>(Module{std::move(m)});
    // One encode and decode prove the module runs at its declared shape.
    Observation probe;
    probe.side = cv::Mat(shape.image_size, shape.image_size, CV_8UC3, cv::Scalar::all(128));
    probe.wrist = probe.side;
    auto latent = policy.encode(probe);
    if (!latent) return Error{fmt::format("{}: {}", path, latent.error().message)};
    if (static_cast<int>(latent->size()) != shape.embedding_dim) {
        return Error{fmt::format("{}: encode gives {} values, embedding_dim says {}", path, latent->size(),
                                 shape.embedding_dim)};
    }
    if (auto mixture = policy.decode(*latent); !mixture) {
        return Error{fmt::format("{}: {}", path, mixture.error().message)};
    }
    return policy;
}

Result<void> VisuomotorPolicy::save(const std::string& path) const {
    nlohmann::json metadata = metadata_;
    metadata["format_version"] = format_version;
    const std::string temporary = path + ".partial";
    try {
        module_->script.save(temporary, {{metadata_file, metadata.dump(2)}});
    } catch (const std::exception& error) {
        return Error{fmt::format("{}: cannot write the policy: {}", path, torch_message(error))};
    }
    std::error_code ec;
    std::filesystem::rename(temporary, path, ec);
    if (ec) {
        return Error{fmt::format("{}: cannot move the policy into place: {}", path, ec.message())};
    }
    return success();
}

VisuomotorPolicy VisuomotorPolicy::clone() const {
    VisuomotorPolicy copy = *this;
    copy.module_ = std::make_shared<Module>(Module{module_->script.deepcopy()});
    return copy;
}

Result<std::vector<float>> VisuomotorPolicy::encode(const Observation& observation) const {
    auto inputs = to_inputs(observation);
    if (!inputs) return inputs.error();
    try {
        torch::NoGradGuard no_grad;
        const torch::Tensor latent =
            module_->script.get_method("encode")({inputs->side, inputs->wrist, inputs->proprio})
                .toTensor()
                .contiguous();
        const float* data = latent.data_ptr<float>();
        return std::vector<float>(data, data + latent.numel());
    } catch (const std::exception& error) {
        return Error{fmt::format("policy encode: {}", torch_message(error))};
    }
}

Result<ChunkMixture> VisuomotorPolicy::decode(const std::vector<float>& latent) const {
    if (static_cast<int>(latent.size()) != shape_.embedding_dim) {
        return Error{fmt::format("policy decode: a latent of {} values, the model's has {}", latent.size(),
                                 shape_.embedding_dim)};
    }
    try {
        torch::NoGradGuard no_grad;
        const auto input = torch::tensor(latent).reshape({1, shape_.embedding_dim});
        const auto out = module_->script.get_method("decode")({input}).toTuple();
        if (out->elements().size() != 3) {
            return Error{"policy decode: the module's decode does not return (weights, means, spreads)"};
        }
        const torch::Tensor log_weights = out->elements()[0].toTensor().to(torch::kFloat).contiguous();
        const torch::Tensor mean = out->elements()[1].toTensor().to(torch::kFloat).contiguous();
        const torch::Tensor std = out->elements()[2].toTensor().to(torch::kFloat).contiguous();
        ChunkMixture mixture;
        const auto modes = static_cast<std::size_t>(shape_.modes);
        const auto horizon = static_cast<std::size_t>(shape_.horizon);
        const auto values = static_cast<std::int64_t>(modes * horizon * action_size);
        if (log_weights.numel() != shape_.modes || mean.numel() != values || std.numel() != values) {
            return Error{
                fmt::format("policy decode: outputs of {}, {} and {} values; modes {} and horizon {} make {}, {} "
                            "and {}",
                            log_weights.numel(), mean.numel(), std.numel(), modes, horizon, modes, values, values)};
        }
        const float* w = log_weights.data_ptr<float>();
        const float* m = mean.data_ptr<float>();
        const float* s = std.data_ptr<float>();
        for (std::size_t k = 0; k < modes; ++k) {
            mixture.weights.push_back(std::exp(static_cast<double>(w[k])));
            ActionChunk mu(horizon), sigma(horizon);
            for (std::size_t t = 0; t < horizon; ++t) {
                for (std::size_t a = 0; a < action_size; ++a) {
                    const std::size_t at = (k * horizon + t) * action_size + a;
                    mu[t][a] = m[at];
                    sigma[t][a] = s[at];
                }
            }
            mixture.means.push_back(std::move(mu));
            mixture.stds.push_back(std::move(sigma));
        }
        return mixture;
    } catch (const std::exception& error) {
        return Error{fmt::format("policy decode: {}", torch_message(error))};
    }
}

std::string network_fingerprint() {
    return fmt::format("{}|{}|{}", network_source, regression_weight, format_version);
}

void set_threads(int threads) {
    if (threads > 0) {
        at::set_num_threads(threads);
    }
}

}  // namespace armada::policy
