// LibTorch's side of the learned policy, inside the armada-torch module
// (torch_engine.hpp): the network built, loaded, saved, run.

#include <ATen/Parallel.h>
#include <fmt/format.h>
#include <torch/script.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "../network.hpp"
#include "../torch_engine.hpp"
#include "module.hpp"

namespace armada::policy {

namespace {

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

Result<VisuomotorPolicy> torch_create(const PolicyShape& shape, const Normalisation& normalisation,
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
    return PolicyInternals::make(shape, nlohmann::json::object(),
                                 std::make_shared<VisuomotorPolicy::Module>(VisuomotorPolicy::Module{std::move(m)}));
}

Result<VisuomotorPolicy> torch_load(const std::string& path) {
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
    struct Field {
        const char* name;
        int* into;
    };
    auto version = int_attribute(m, "format_version");
    if (!version) return Error{fmt::format("{}: {}", path, version.error().message)};
    if (*version != format_version) {
        return Error{fmt::format("{}: policy format {} (this armada reads format {})", path, *version, format_version)};
    }
    PolicyShape shape;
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
    nlohmann::json metadata = nlohmann::json::object();
    if (!extra[metadata_file].empty()) {
        auto parsed = nlohmann::json::parse(extra[metadata_file], nullptr, false);
        if (parsed.is_discarded() || !parsed.is_object()) {
            return Error{fmt::format("{}: {} inside the file is not a JSON object", path, metadata_file)};
        }
        metadata = std::move(parsed);
    }
    m.eval();
    VisuomotorPolicy policy = PolicyInternals::make(
        shape, std::move(metadata), std::make_shared<VisuomotorPolicy::Module>(VisuomotorPolicy::Module{std::move(m)}));
    // One encode and decode prove the module runs at its declared shape.
    Observation probe;
    probe.side = cv::Mat(shape.image_size, shape.image_size, CV_8UC3, cv::Scalar::all(128));
    probe.wrist = probe.side;
    auto latent = torch_encode(policy, probe);
    if (!latent) return Error{fmt::format("{}: {}", path, latent.error().message)};
    if (static_cast<int>(latent->size()) != shape.embedding_dim) {
        return Error{fmt::format("{}: encode gives {} values, embedding_dim says {}", path, latent->size(),
                                 shape.embedding_dim)};
    }
    if (auto mixture = torch_decode(policy, *latent); !mixture) {
        return Error{fmt::format("{}: {}", path, mixture.error().message)};
    }
    return policy;
}

Result<void> torch_save(const VisuomotorPolicy& policy, const std::string& path) {
    nlohmann::json metadata = policy.metadata();
    metadata["format_version"] = format_version;
    const std::string temporary = path + ".partial";
    try {
        PolicyInternals::module(policy).script.save(temporary, {{metadata_file, metadata.dump(2)}});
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

VisuomotorPolicy torch_clone(const VisuomotorPolicy& policy) {
    return PolicyInternals::make(policy.shape(), policy.metadata(),
                                 std::make_shared<VisuomotorPolicy::Module>(
                                     VisuomotorPolicy::Module{PolicyInternals::module(policy).script.deepcopy()}));
}

Result<std::vector<float>> torch_encode(const VisuomotorPolicy& policy, const Observation& observation) {
    auto inputs = to_inputs(observation);
    if (!inputs) return inputs.error();
    try {
        torch::NoGradGuard no_grad;
        const torch::Tensor latent = PolicyInternals::module(policy)
                                         .script.get_method("encode")({inputs->side, inputs->wrist, inputs->proprio})
                                         .toTensor()
                                         .contiguous();
        const float* data = latent.data_ptr<float>();
        return std::vector<float>(data, data + latent.numel());
    } catch (const std::exception& error) {
        return Error{fmt::format("policy encode: {}", torch_message(error))};
    }
}

Result<ChunkMixture> torch_decode(const VisuomotorPolicy& policy, const std::vector<float>& latent) {
    const PolicyShape& shape = policy.shape();
    if (static_cast<int>(latent.size()) != shape.embedding_dim) {
        return Error{fmt::format("policy decode: a latent of {} values, the model's has {}", latent.size(),
                                 shape.embedding_dim)};
    }
    try {
        torch::NoGradGuard no_grad;
        const auto input = torch::tensor(latent).reshape({1, shape.embedding_dim});
        const auto out = PolicyInternals::module(policy).script.get_method("decode")({input}).toTuple();
        if (out->elements().size() != 3) {
            return Error{"policy decode: the module's decode does not return (weights, means, spreads)"};
        }
        const torch::Tensor log_weights = out->elements()[0].toTensor().to(torch::kFloat).contiguous();
        const torch::Tensor mean = out->elements()[1].toTensor().to(torch::kFloat).contiguous();
        const torch::Tensor std = out->elements()[2].toTensor().to(torch::kFloat).contiguous();
        ChunkMixture mixture;
        const auto modes = static_cast<std::size_t>(shape.modes);
        const auto horizon = static_cast<std::size_t>(shape.horizon);
        const auto values = static_cast<std::int64_t>(modes * horizon * action_size);
        if (log_weights.numel() != shape.modes || mean.numel() != values || std.numel() != values) {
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

void torch_set_threads(int threads) {
    if (threads > 0) {
        at::set_num_threads(threads);
    }
}

}  // namespace armada::policy
