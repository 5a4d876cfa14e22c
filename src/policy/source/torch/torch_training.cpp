// LibTorch's side of training, inside the armada-torch module (torch_engine.hpp).

#include <fmt/format.h>
#include <torch/script.h>
// after script.h: these headers assume its declarations
#include <torch/nn/utils/clip_grad.h>
#include <torch/optim/adamw.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>
#include <thread>

#include "../torch_engine.hpp"
#include "module.hpp"

namespace armada::policy {

namespace {

// Every row of both cameras, pooled to the model's size and preprocessed once: [N, 3, S, S].
struct Prepared {
    torch::Tensor side, wrist, proprio, chunks, weights;  // [N,3,S,S] x2, [N,10], [N,H,4], [N]
};

torch::Tensor images(const std::vector<std::uint8_t>& bytes, const zarr::ReplayBuffer& data,
                     torch::jit::Module& script) {
    const auto rows = static_cast<std::int64_t>(data.rows);
    auto all =
        torch::from_blob(const_cast<std::uint8_t*>(bytes.data()), {rows, data.height, data.width, 3}, torch::kUInt8);
    std::vector<torch::Tensor> parts;
    constexpr std::int64_t block = 256;  // bounded peak memory of the float conversion
    for (std::int64_t first = 0; first < rows; first += block) {
        const auto slice = all.slice(0, first, std::min(rows, first + block));
        parts.push_back(script.get_method("preprocess")({slice}).toTensor());
    }
    return torch::cat(parts, 0).contiguous();
}

Prepared prepare(const zarr::ReplayBuffer& data, const VisuomotorPolicy& policy) {
    torch::NoGradGuard no_grad;
    auto& script = PolicyInternals::module(policy).script;
    Prepared p;
    p.side = images(data.side, data, script);
    p.wrist = images(data.wrist, data, script);
    const auto rows = static_cast<std::int64_t>(data.rows);
    const int horizon = policy.shape().horizon;
    std::vector<float> proprio(static_cast<std::size_t>(rows) * proprio_size);
    std::vector<float> chunks(static_cast<std::size_t>(rows * horizon) * action_size);
    std::size_t begin = 0;
    for (const std::int64_t end_row : data.episode_ends) {
        const auto end = static_cast<std::size_t>(end_row);
        for (std::size_t r = begin; r < end; ++r) {
            for (std::size_t k = 0; k < 9; ++k)
                proprio[r * proprio_size + k] = static_cast<float>(data.tcp_pose[r * 9 + k]);
            proprio[r * proprio_size + 9] = static_cast<float>(data.gripper[r]);
            for (int t = 0; t < horizon; ++t) {
                const std::size_t source = r + static_cast<std::size_t>(t);
                // Past the episode's end the arm holds still with its last gripper command.
                StepAction a = step_action(data, std::min(source, end - 1));
                if (source >= end) a[0] = a[1] = a[2] = 0.0F;
                std::copy(a.begin(), a.end(),
                          chunks.begin() + static_cast<std::ptrdiff_t>((r * horizon + t) * action_size));
            }
        }
        begin = end;
    }
    p.proprio = torch::tensor(proprio).reshape({rows, proprio_size});
    p.chunks = torch::tensor(chunks).reshape({rows, horizon, action_size});
    p.weights = data.sample_weight.empty() ? torch::ones({rows}) : torch::tensor(data.sample_weight);
    return p;
}

// Each image of the batch shifted by up to `shift` pixels (edges replicated).
torch::Tensor shifted(const torch::Tensor& batch, int shift, std::mt19937& rng) {
    if (shift <= 0) return batch;
    const auto size = batch.size(2);
    const auto padded = torch::replication_pad2d(batch, {shift, shift, shift, shift});
    std::uniform_int_distribution<int> offset(0, 2 * shift);
    std::vector<torch::Tensor> out;
    for (std::int64_t b = 0; b < batch.size(0); ++b) {
        out.push_back(padded[b].narrow(1, offset(rng), size).narrow(2, offset(rng), size));
    }
    return torch::stack(out);
}

torch::Tensor batch_loss(torch::jit::Module& script, const Prepared& p, const torch::Tensor& index,
                         const torch::Tensor& side, const torch::Tensor& wrist) {
    const auto latent =
        script.get_method("encode_preprocessed")({side, wrist, p.proprio.index_select(0, index)}).toTensor();
    const auto loss = script.get_method("loss")({latent, p.chunks.index_select(0, index)}).toTensor();
    const auto weights = p.weights.index_select(0, index);
    return (loss * weights).sum() / weights.sum().clamp_min(1e-6);
}

}  // namespace

Result<TrainingReport> torch_train(VisuomotorPolicy& policy, const zarr::ReplayBuffer& data,
                                   const TrainingOptions& options) {
    if (data.rows == 0 || data.episode_ends.empty()) {
        return Error{"training data: the replay buffer holds no rows"};
    }
    if (options.epochs < 1 || options.batch_size < 1 || !(options.learning_rate > 0.0)) {
        return Error{"training: epochs and batch_size must be at least 1 and the learning rate positive"};
    }
    if (!(options.validation_share >= 0.0 && options.validation_share < 1.0)) {
        return Error{fmt::format("training: validation_share {} must lie in [0, 1)", options.validation_share)};
    }
    const auto started = std::chrono::steady_clock::now();
    torch_set_threads(options.threads > 0 ? options.threads : static_cast<int>(std::thread::hardware_concurrency()));
    torch::manual_seed(options.seed);
    std::mt19937 rng(options.seed);
    auto& script = PolicyInternals::module(policy).script;
    TrainingReport report;
    report.rows = data.rows;
    report.episodes = data.episode_count();
    try {
        const Prepared p = prepare(data, policy);
        // Whole episodes held out, drawn by the seed.
        std::vector<std::size_t> episodes(data.episode_count());
        std::iota(episodes.begin(), episodes.end(), 0);
        std::shuffle(episodes.begin(), episodes.end(), rng);
        // At least one episode held out when there are two or more and a share is asked for.
        const std::size_t held =
            episodes.size() > 1 && options.validation_share > 0.0
                ? std::clamp<std::size_t>(static_cast<std::size_t>(std::round(options.validation_share *
                                                                              static_cast<double>(episodes.size()))),
                                          1, episodes.size() - 1)
                : 0;
        std::vector<std::int64_t> training, validation;
        for (std::size_t k = 0; k < episodes.size(); ++k) {
            const std::size_t e = episodes[k];
            const auto begin = e == 0 ? 0 : data.episode_ends[e - 1];
            for (auto r = begin; r < data.episode_ends[e]; ++r) (k < held ? validation : training).push_back(r);
        }
        report.training_rows = training.size();
        report.validation_rows = validation.size();
        if (training.empty()) {
            return Error{"training data: no rows left to train on after holding out the validation episodes"};
        }

        std::vector<torch::Tensor> parameters;
        for (auto parameter : script.parameters()) {
            parameter.requires_grad_(true);
            parameters.push_back(parameter);
        }
        script.train();
        torch::optim::AdamW optimiser(
            parameters, torch::optim::AdamWOptions(options.learning_rate).weight_decay(options.weight_decay));
        const auto batches = static_cast<int>((training.size() + options.batch_size - 1) / options.batch_size);
        const int total_steps = std::max(1, batches * options.epochs);
        int step = 0;
        for (int epoch = 0; epoch < options.epochs; ++epoch) {
            std::shuffle(training.begin(), training.end(), rng);
            double loss_sum = 0.0;
            for (int b = 0; b < batches; ++b) {
                // Cosine decay of the learning rate over the whole run.
                const double rate = options.learning_rate * 0.5 * (1.0 + std::cos(M_PI * step / total_steps));
                for (auto& group : optimiser.param_groups()) {
                    static_cast<torch::optim::AdamWOptions&>(group.options()).lr(rate);
                }
                const auto first = training.begin() + static_cast<std::ptrdiff_t>(b) * options.batch_size;
                const auto last = training.begin() +
                                  std::min<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(training.size()),
                                                           static_cast<std::ptrdiff_t>(b + 1) * options.batch_size);
                const auto index = torch::tensor(std::vector<std::int64_t>(first, last));
                const auto loss =
                    batch_loss(script, p, index, shifted(p.side.index_select(0, index), options.shift, rng),
                               shifted(p.wrist.index_select(0, index), options.shift, rng));
                optimiser.zero_grad();
                loss.backward();
                torch::nn::utils::clip_grad_norm_(parameters, 10.0);
                optimiser.step();
                loss_sum += loss.item<double>();
                ++step;
            }
            const double mean = loss_sum / std::max(1, batches);
            if (!std::isfinite(mean)) {
                return Error{fmt::format("training diverged at epoch {} (loss {})", epoch + 1, mean)};
            }
            if (epoch == 0) report.first_loss = mean;
            report.final_loss = mean;
            report.epochs = epoch + 1;
            if (options.progress) options.progress(epoch + 1, options.epochs, mean);
        }
        for (auto& parameter : parameters) parameter.requires_grad_(false);
        script.eval();
        if (!validation.empty()) {
            torch::NoGradGuard no_grad;
            const auto index = torch::tensor(validation);
            report.validation_loss =
                batch_loss(script, p, index, p.side.index_select(0, index), p.wrist.index_select(0, index))
                    .item<double>();
        }
    } catch (const std::exception& error) {
        for (auto parameter : script.parameters()) parameter.requires_grad_(false);
        script.eval();
        const auto* c10 = dynamic_cast<const c10::Error*>(&error);
        return Error{fmt::format("training: {}", c10 != nullptr ? c10->what_without_backtrace() : error.what())};
    }
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    return report;
}

}  // namespace armada::policy
