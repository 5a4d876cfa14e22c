// The queue's orders (docs/dispatch.md, "Policies").

#include <cmath>

#include "armada/dispatch/dispatcher.hpp"

namespace armada::dispatch {

namespace {

double margin(const msg::InterventionRequest& r) {
    return r.threshold() > 0.0 ? r.index() / r.threshold() : 0.0;
}

class Fifo final : public PriorityPolicy {
public:
    std::string_view name() const override { return "fifo"; }
    Key key(const Waiting& w, std::int64_t) const override {
        return {0.0, 0.0, static_cast<double>(w.request.enqueued_ns())};
    }
};

// The request whose index is furthest over its threshold first.
class Margin final : public PriorityPolicy {
public:
    std::string_view name() const override { return "margin"; }
    Key key(const Waiting& w, std::int64_t) const override {
        return {-margin(w.request), 0.0, static_cast<double>(w.request.enqueued_ns())};
    }
};

// Margin plus a priority that grows with waiting time, so nothing starves.
class Ageing final : public PriorityPolicy {
public:
    explicit Ageing(double per_s) : per_s_(per_s) {}
    std::string_view name() const override { return "ageing"; }
    Key key(const Waiting& w, std::int64_t now) const override {
        const double waited_s = std::max<double>(0.0, static_cast<double>(now - w.request.enqueued_ns()) / 1e9);
        return {-(margin(w.request) + per_s_ * waited_s), 0.0, static_cast<double>(w.request.enqueued_ns())};
    }

private:
    double per_s_;
};

// Fleet-DAgger's lexicographic order (Hoque et al.): robots that need a reset
// to continue (a timed-out episode) before risky ones (alerts, by margin),
// before requests for help; oldest first within a class.
class FleetDagger final : public PriorityPolicy {
public:
    std::string_view name() const override { return "fleet_dagger"; }
    Key key(const Waiting& w, std::int64_t) const override {
        double rank = 2.0;
        switch (w.request.reason()) {
            case msg::REASON_OPERATOR_LOST: rank = 0.0; break;
            case msg::REASON_EPISODE_TIMEOUT: rank = 0.0; break;
            case msg::REASON_FLOAT_ALERT: rank = 1.0; break;
            case msg::REASON_MANUAL_HELP: rank = 2.0; break;
        }
        return {rank, rank == 1.0 ? -margin(w.request) : 0.0, static_cast<double>(w.request.enqueued_ns())};
    }
};

}  // namespace

std::unique_ptr<PriorityPolicy> make_policy(config::DispatchPolicy policy, double ageing_per_s) {
    switch (policy) {
        case config::DispatchPolicy::fifo: return std::make_unique<Fifo>();
        case config::DispatchPolicy::margin: return std::make_unique<Margin>();
        case config::DispatchPolicy::ageing: return std::make_unique<Ageing>(ageing_per_s);
        case config::DispatchPolicy::fleet_dagger: return std::make_unique<FleetDagger>();
    }
    return std::make_unique<Fifo>();
}

}  // namespace armada::dispatch
