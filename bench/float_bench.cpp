// FLOAT's online index, measured: a whole episode evaluated at every step on
// a synthetic trajectory-like library, per-step latency at t0 = L/4, L/2, L,
// median and p99 over the episode, and the episode total. In the same run:
// the machine's memory bandwidth, giving the traffic bound for the Sinkhorn
// iterations actually run, and (with --pot) POT's ot.sinkhorn on identical
// inputs through bench/pot_reference.py, once on netlib's reference BLAS and
// once on OpenBLAS.

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numeric>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "armada/float_core/online_float.hpp"

namespace {

namespace fc = armada::float_core;
using Clock = std::chrono::steady_clock;

struct Case {
    int experts;
    int length;
    int dim;
    double epsilon;
    double tolerance;  // the fast path's stop rule
};

// Smooth demonstrations around one random walk; the rollout follows it and drifts.
struct Inputs {
    std::vector<fc::NpyMatrix> demos;
    fc::EmbeddingMatrix rollout;
};

Inputs make_inputs(const Case& c, std::uint32_t seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> normal;
    fc::NpyMatrix base(c.length, c.dim);
    for (int k = 0; k < c.dim; ++k) {
        base(0, k) = normal(rng);
    }
    for (int t = 1; t < c.length; ++t) {
        for (int k = 0; k < c.dim; ++k) {
            base(t, k) = base(t - 1, k) + 0.3 * normal(rng);
        }
    }
    Inputs inputs;
    for (int n = 0; n < c.experts; ++n) {
        const int length = n == 0 ? c.length : c.length * 3 / 4 + static_cast<int>(rng() % (c.length / 4 + 1));
        fc::NpyMatrix demo(length, c.dim);
        for (int t = 0; t < length; ++t) {
            for (int k = 0; k < c.dim; ++k) {
                demo(t, k) = base(t, k) + 0.2 * normal(rng);
            }
        }
        inputs.demos.push_back(std::move(demo));
    }
    std::vector<double> drift(static_cast<std::size_t>(c.dim));
    for (double& x : drift) {
        x = normal(rng);
    }
    inputs.rollout.resize(c.length, c.dim);
    for (int t = 0; t < c.length; ++t) {
        const double amount = 1.5 * t / c.length;
        for (int k = 0; k < c.dim; ++k) {
            inputs.rollout(t, k) =
                static_cast<float>(base(t, k) + 0.2 * normal(rng) + amount * drift[static_cast<std::size_t>(k)]);
        }
    }
    return inputs;
}

// Streaming read bandwidth in bytes per second over a buffer far larger than the caches.
double memory_bandwidth() {
    std::vector<float> buffer(64 * 1024 * 1024, 1.0F);  // 256 MiB
    double best = 0.0;
    volatile double sink = 0.0;
    for (int repeat = 0; repeat < 5; ++repeat) {
        const auto start = Clock::now();
        double sum = 0.0;
#pragma omp simd reduction(+ : sum)
        for (std::size_t i = 0; i < buffer.size(); ++i) {
            sum += static_cast<double>(buffer[i]);
        }
        const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
        sink = sink + sum;
        best = std::max(best, static_cast<double>(buffer.size() * sizeof(float)) / seconds);
    }
    return best;
}

double quantile(std::vector<double> values, double q) {
    std::sort(values.begin(), values.end());
    return values[std::min(values.size() - 1, static_cast<std::size_t>(q * static_cast<double>(values.size())))];
}

// Debian's BLAS implementations for libblas.so.3, by the folders holding
// each (its LAPACK too, or OpenBLAS's LAPACK would pull OpenBLAS back in).
std::vector<std::pair<std::string, std::string>> blas_choices() {
    const std::string lib = "/usr/lib/x86_64-linux-gnu";
    const std::string openblas =
        std::filesystem::exists(lib + "/openblas-pthread/libblas.so.3") ? "/openblas-pthread" : "/openblas-openmp";
    return {{"reference", lib + "/blas:" + lib + "/lapack"}, {"openblas", lib + openblas}};
}

// The first step whose index is above the threshold (0: none).
int first_crossing(const std::vector<double>& indices, double threshold) {
    for (std::size_t t = 0; t < indices.size(); ++t) {
        if (indices[t] > threshold) {
            return static_cast<int>(t) + 1;
        }
    }
    return 0;
}

// The stop rule's error against the same solver run to a tolerance 100 times
// finer than the default (as fine as its float sums reliably reach; where they
// do not, within 20000 iterations, the count is reported): the largest
// |lambda - lambda_converged| over the episode, and for 199 thresholds evenly
// spread over the converged index's range, how many first crossings (alert
// steps) differ.
struct ConvergedRun {
    std::vector<double> indices;
    int unconverged_steps = 0;  // where even the fine tolerance was out of reach
};

nlohmann::json stop_rule_error(const std::vector<double>& indices, const ConvergedRun& reference) {
    const std::vector<double>& converged = reference.indices;
    double worst = 0.0;
    for (std::size_t t = 0; t < indices.size(); ++t) {
        worst = std::max(worst, std::abs(indices[t] - converged[t]));
    }
    const auto [low, high] = std::minmax_element(converged.begin(), converged.end());
    constexpr int thresholds = 199;
    int differing = 0;
    for (int k = 1; k <= thresholds; ++k) {
        const double threshold = *low + (*high - *low) * k / (thresholds + 1.0);
        differing += first_crossing(indices, threshold) != first_crossing(converged, threshold) ? 1 : 0;
    }
    return {{"max_index_error", worst},
            {"thresholds", thresholds},
            {"alert_steps_differing", differing},
            {"reference_unconverged_steps", reference.unconverged_steps}};
}

ConvergedRun converged_indices(const std::shared_ptr<const fc::ExpertLibrary>& library,
                               const fc::EmbeddingMatrix& rollout, fc::FloatOptions options) {
    options.fast_tolerance = 1e-6;
    options.sinkhorn.max_iterations = 20000;
    fc::OnlineFloat online(library, options);
    ConvergedRun run;
    for (int t = 0; t < rollout.rows(); ++t) {
        auto evaluation = online.step(fc::embedding_row(rollout, t));
        if (!evaluation || !evaluation->has_value()) {
            throw std::runtime_error(evaluation ? "no evaluation" : evaluation.error().message);
        }
        run.unconverged_steps += (**evaluation).converged ? 0 : 1;
        run.indices.push_back((**evaluation).index);
    }
    return run;
}

nlohmann::json run_case(const Case& c, fc::ExpertSelection selection, double bandwidth, const std::string& pot_script,
                        const std::string& work_dir) {
    const Inputs inputs = make_inputs(c, 20261213);
    std::vector<std::string> names;
    for (int n = 0; n < c.experts; ++n) {
        names.push_back(fmt::format("demo_{:03d}", n));
    }
    auto library = fc::ExpertLibrary::from_matrices(inputs.demos, names);
    if (!library) {
        throw std::runtime_error(library.error().message);
    }
    auto shared = std::make_shared<const fc::ExpertLibrary>(std::move(library).value());
    fc::FloatOptions options;
    options.sinkhorn.epsilon = c.epsilon;
    options.selection = selection;
    options.fast_tolerance = c.tolerance;
    fc::OnlineFloat online(shared, options);

    std::vector<double> step_ms;
    std::vector<int> iterations;
    std::vector<int> solved;
    std::vector<double> indices;
    int unconverged = 0;
    const auto episode_start = Clock::now();
    for (int t = 0; t < c.length; ++t) {
        const auto start = Clock::now();
        auto evaluation = online.step(fc::embedding_row(inputs.rollout, t));
        const double ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
        if (!evaluation || !evaluation->has_value()) {
            throw std::runtime_error(evaluation ? "no evaluation" : evaluation.error().message);
        }
        step_ms.push_back(ms);
        iterations.push_back((**evaluation).iterations);
        solved.push_back((**evaluation).experts_solved);
        indices.push_back((**evaluation).index);
        unconverged += (**evaluation).converged ? 0 : 1;
    }
    const double episode_ms = std::chrono::duration<double, std::milli>(Clock::now() - episode_start).count();

    nlohmann::json out{{"experts", c.experts},
                       {"length", c.length},
                       {"dim", c.dim},
                       {"epsilon", c.epsilon},
                       {"tolerance", c.tolerance},
                       {"stop_rule", stop_rule_error(indices, converged_indices(shared, inputs.rollout, options))},
                       {"selection", selection == fc::ExpertSelection::minimum ? "min" : "balanced_argmin"},
                       {"median_ms", quantile(step_ms, 0.5)},
                       {"p99_ms", quantile(step_ms, 0.99)},
                       {"episode_ms", episode_ms},
                       {"unconverged_steps", unconverged}};
    nlohmann::json at = nlohmann::json::array();
    for (int t0 : {c.length / 4, c.length / 2, c.length}) {
        const auto k = static_cast<std::size_t>(t0 - 1);
        // Two bounds from the machine's streaming bandwidth: the iterations'
        // traffic (each reads every solved expert's 2-byte kernel once) and
        // one pass over the data a step must read (every expert's kernel and
        // cost, 2 bytes each), which is all a step would cost if no
        // iteration had to go back to memory.
        const double entries = static_cast<double>(c.length) * (t0 + 1);
        const double iteration_bytes = static_cast<double>(iterations[k]) * entries * 2.0;
        const double one_pass_bytes = static_cast<double>(solved[k]) * entries * 4.0;
        at.push_back({{"t0", t0},
                      {"ms", step_ms[k]},
                      {"iterations", iterations[k]},
                      {"experts_solved", solved[k]},
                      {"index", indices[k]},
                      {"traffic_bound_ms", iteration_bytes / bandwidth * 1e3},
                      {"one_pass_ms", one_pass_bytes / bandwidth * 1e3}});
    }
    out["at"] = at;

    if (!pot_script.empty()) {
        const std::string dir = fmt::format("{}/case_{}_{}_{}_{}", work_dir, c.experts, c.length, c.dim, c.epsilon);
        std::filesystem::create_directories(dir + "/experts");
        for (int n = 0; n < c.experts; ++n) {
            const fc::EmbeddingMatrix demo = inputs.demos[static_cast<std::size_t>(n)].cast<float>();
            (void)fc::write_npy(fmt::format("{}/experts/{}.npy", dir, names[static_cast<std::size_t>(n)]), demo);
        }
        (void)fc::write_npy(dir + "/rollout.npy", inputs.rollout);
        const std::string form = selection == fc::ExpertSelection::minimum ? "partial" : "balanced";
        // POT on each BLAS Debian ships, chosen for its process alone by the
        // library path (the system's alternative is left as it is): netlib's
        // reference BLAS and OpenBLAS. The speedup is against the faster.
        for (const auto& [blas, libraries] : blas_choices()) {
            const std::string blas_folder = libraries.substr(0, libraries.find(':'));
            if (!std::filesystem::exists(blas_folder + "/libblas.so.3")) {
                out["pot"][blas] = {{"missing", blas_folder + "/libblas.so.3"}};
                continue;
            }
            const std::string command = fmt::format(
                "LD_LIBRARY_PATH={} OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 /usr/bin/python3 {} {} {} {} {} {} {}",
                libraries, pot_script, dir, c.epsilon, form, c.length / 4, c.length / 2, c.length);
            std::string output;
            if (FILE* pipe = popen(command.c_str(), "r")) {
                char buffer[4096];
                while (fgets(buffer, sizeof(buffer), pipe) != nullptr) {
                    output += buffer;
                }
                pclose(pipe);
            }
            const auto pot = nlohmann::json::parse(output, nullptr, false);
            if (pot.is_discarded()) {
                out["pot"][blas] = {{"failed", command}};
                continue;
            }
            out["pot"][blas] = pot;
            for (std::size_t i = 0; i < out["at"].size(); ++i) {
                auto& a = out["at"][i];
                const double pot_ms = pot["update_ms"][i].get<double>();
                a["pot_ms_" + blas] = pot_ms;
                if (!a.contains("pot_ms") || pot_ms < a["pot_ms"].get<double>()) {
                    a["pot_ms"] = pot_ms;
                    a["pot_blas"] = blas;
                    a["speedup"] = pot_ms / a["ms"].get<double>();
                }
                a["pot_index"] = pot["index"][i];
                a["index_difference"] = std::abs(pot["index"][i].get<double>() - a["index"].get<double>());
            }
        }
    }
    return out;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"FLOAT online index benchmark"};
    std::vector<int> experts{50};
    std::vector<int> lengths{500};
    std::vector<int> dims{64};
    std::vector<double> epsilons{0.05};
    std::vector<double> tolerances{fc::FloatOptions{}.fast_tolerance};
    std::string selection = "min";
    bool pot = false;
    bool json = false;
    app.add_option("--experts", experts, "N values")->expected(1, 10);
    app.add_option("--lengths", lengths, "L values")->expected(1, 10);
    app.add_option("--dims", dims, "d values")->expected(1, 10);
    app.add_option("--epsilons", epsilons, "epsilon values")->expected(1, 10);
    app.add_option("--tolerances", tolerances, "Fast-path stop tolerances (L1 column-marginal error)")
        ->expected(1, 10)
        ->check(CLI::PositiveNumber);
    app.add_option("--selection", selection, "min or balanced_argmin")
        ->check(CLI::IsMember({"min", "balanced_argmin"}));
    app.add_flag("--pot", pot, "Also time POT's ot.sinkhorn on identical inputs");
    app.add_flag("--json", json, "Print JSON");
    CLI11_PARSE(app, argc, argv);

    const double bandwidth = memory_bandwidth();
    std::cerr << fmt::format("memory read bandwidth: {:.1f} GB/s\n", bandwidth / 1e9);
    const std::string work_dir =
        (std::filesystem::temp_directory_path() / fmt::format("armada-float-bench-{}", getpid())).string();
    const std::string pot_script = pot ? std::string(ARMADA_BENCH_DIR) + "/pot_reference.py" : "";
    nlohmann::json results = nlohmann::json::array();
    const auto mode = selection == "min" ? fc::ExpertSelection::minimum : fc::ExpertSelection::balanced_argmin;
    for (int n : experts) {
        for (int l : lengths) {
            for (int d : dims) {
                for (double e : epsilons) {
                    for (double tolerance : tolerances) {
                        std::cerr << fmt::format("N={} L={} d={} eps={} tolerance={}...\n", n, l, d, e, tolerance);
                        auto r = run_case({n, l, d, e, tolerance}, mode, bandwidth, pot_script, work_dir);
                        if (!json) {
                            const auto& stop = r["stop_rule"];
                            std::cout << fmt::format(
                                "N={:<4} L={:<5} d={:<4} eps={:<5} tol={:<7} median {:8.3f} ms  p99 {:8.3f} ms  "
                                "episode {:9.1f} ms  unconverged {}  |dlambda| vs converged {:.1e}, alert steps "
                                "differing {}/{}{}\n",
                                n, l, d, e, tolerance, r["median_ms"].get<double>(), r["p99_ms"].get<double>(),
                                r["episode_ms"].get<double>(), r["unconverged_steps"].get<int>(),
                                stop["max_index_error"].get<double>(), stop["alert_steps_differing"].get<int>(),
                                stop["thresholds"].get<int>(),
                                stop["reference_unconverged_steps"].get<int>() == 0
                                    ? std::string()
                                    : fmt::format(" (the 1e-6 reference missed its tolerance at {} steps)",
                                                  stop["reference_unconverged_steps"].get<int>()));
                            for (const auto& a : r["at"]) {
                                std::cout << fmt::format(
                                    "    t0={:<5} {:8.3f} ms  iters {:6}  solved {:4}  bound {:8.3f} ms  one pass "
                                    "{:7.3f} ms",
                                    a["t0"].get<int>(), a["ms"].get<double>(), a["iterations"].get<int>(),
                                    a["experts_solved"].get<int>(), a["traffic_bound_ms"].get<double>(),
                                    a["one_pass_ms"].get<double>());
                                for (const char* blas : {"reference", "openblas"}) {
                                    const std::string key = std::string("pot_ms_") + blas;
                                    if (a.contains(key)) {
                                        std::cout
                                            << fmt::format("  POT/{} {:9.1f} ms ({:6.1f}x)", blas, a[key].get<double>(),
                                                           a[key].get<double>() / a["ms"].get<double>());
                                    }
                                }
                                if (a.contains("pot_ms")) {
                                    std::cout << fmt::format("  |dlambda| {:.2e}", a["index_difference"].get<double>());
                                }
                                std::cout << '\n';
                            }
                        }
                        results.push_back(std::move(r));
                    }
                }
            }
        }
    }
    std::filesystem::remove_all(work_dir);
    if (json) {
        std::cout << nlohmann::json{{"bandwidth_gb_s", bandwidth / 1e9}, {"cases", results}}.dump(2) << '\n';
    }
    return 0;
}
