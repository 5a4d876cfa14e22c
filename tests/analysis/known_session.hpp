#pragma once

// A hand-built recording whose metrics are known by hand: eight episodes of
// pick_place on three robots with two operators, written as `armada record`
// writes them. The expected values are derived in the comments.
//
// Round v1 (detector float):
//   A r1#0  policy success, no alert                         -> TN   10 steps
//   B r1#1  alert at 5 (Λ 0.45), rewind to 2, op1 takes over -> TP   2 + 6 human steps, 3 rewound
//   C r2#0  no alert, missed failure                         -> FN   10 steps
//   D r2#1  alert at 4, op2 says false alarm, policy succeeds -> FP  2 + 5 steps, 2 rewound
//   E r3#0  discarded by op1                                 -> no label
//   H r3#1  policy success, no alert                         -> TN   6 steps
//   F r3#2  never ends                                       -> unfinished
//   TPR 1/2, TNR 2/3, accuracy 7/12, SR 3/5, weighted 0.5*0.6 + 2/3*0.4 = 17/30,
//   sample TNR: A 10 + D 9 (one above Λ) + H 6 = 24/25, final success 4/5,
//   human intervention 6/41, 2 rewinds of 5 steps, 1 takeover.
// Round v2: G r1#2 policy success -> TNR 1, TPR none.
//
// The same against the ground truth each robot carries on its EPISODE_END
// (would the policy alone have finished; was the task done): as the
// operators said, except that B was fine (op1 took over a robot that would
// have finished) and E, discarded, would have failed. Round v1:
//   A TN, B FP, C FN, D FP, E FN, H TN (F never ends: no truth)
//   TPR 0/2, TNR 2/4, accuracy 1/4, SR 4/6, weighted 0 + 0.5 * 2/6 = 1/6,
//   sample TNR: A 10 + B 4 of 5 + D 8 of 9 + H 6 = 28/30, final (task done)
//   A B D H: 4/6, human intervention 6/44.
// Fleet: 3 requests, 2 served after 2500 and 1000 ms, 1 never; alerts 3 and
// 5 ms after their embeddings; every index 1 ms; op1 busy 20 s of 100 s, op2
// 20 s of 50 s: occupancy 0.2, 0.4, overall 40/150.

#include <string>

#include "process.hpp"
#include "recording_builder.hpp"

namespace armada::test {

constexpr std::int64_t session_t0 = 1'765'000'000'000'000'000;
constexpr std::int64_t ms = 1'000'000;
constexpr std::int64_t s = 1'000 * ms;

class KnownSession {
public:
    explicit KnownSession(const std::string& path, mcap::WriterOptions options = {}) : out_(path, options) {}

    // Round v1 alone (G, the second round, left out), as a fleet's first recording is.
    KnownSession& first_round_only() {
        second_round_ = false;
        return *this;
    }

    void write() {
        status("op1", msg::OPERATOR_IDLE, "", 0);
        status("op1", msg::OPERATOR_BUSY, "r1", 10 * s);
        status("op1", msg::OPERATOR_IDLE, "", 30 * s);
        status("op2", msg::OPERATOR_IDLE, "", 50 * s);
        status("op2", msg::OPERATOR_BUSY, "r2", 60 * s);
        status("op2", msg::OPERATOR_IDLE, "", 80 * s);

        // A
        at_ = 1 * s;
        threshold(10.0, 0.45);
        begin("r1", "v1", 0);
        for (std::uint32_t t = 1; t <= 10; ++t) policy_step(t, 0, 0.01 * t, 0.5);
        verdict(msg::VERDICT_SUCCESS, "r1");
        end(Truth{true, true});
        // B
        at_ = 5 * s;
        begin("r1", "v1", 1);
        for (std::uint32_t t = 1; t <= 5; ++t) policy_step(t, 0, 0.1 * t, 0.45);
        alert(5, 0, 0.5, 0.45, 2, 3 * ms);
        request("req-b", 2500 * ms);
        event(msg::EVENT_REWIND_DONE, msg::VERDICT_NONE, ref_.robot());
        event(msg::EVENT_TAKEOVER_START, msg::VERDICT_NONE, "op1");
        for (std::uint32_t t = 3; t <= 8; ++t) human_step(t, 1, 0.9, 0.45);
        verdict(msg::VERDICT_SUCCESS, "op1");
        end(Truth{true, true});
        // C
        at_ = 20 * s;
        begin("r2", "v1", 0);
        for (std::uint32_t t = 1; t <= 10; ++t) policy_step(t, 0, 0.02 * t, 0.5);
        end(Truth{false, false});
        verdict(msg::VERDICT_MISSED_FAILURE, "reviewer");  // after the end, as a reviewer judges
        // D
        at_ = 40 * s;
        begin("r2", "v1", 1);
        const double before[] = {0.1, 0.2, 0.3, 0.6};
        for (std::uint32_t t = 1; t <= 4; ++t) policy_step(t, 0, before[t - 1], 0.5);
        alert(4, 0, 0.6, 0.5, 2, 5 * ms);
        request("req-d", 1000 * ms);
        event(msg::EVENT_REWIND_DONE, msg::VERDICT_NONE, ref_.robot());
        verdict(msg::VERDICT_FALSE_ALARM, "op2");
        threshold(7.5, 0.5);  // the false alarm raised Λ
        for (std::uint32_t t = 3; t <= 7; ++t) policy_step(t, 1, 0.1, 0.5);
        verdict(msg::VERDICT_SUCCESS, "r2");
        end(Truth{true, true});
        // E
        at_ = 70 * s;
        begin("r3", "v1", 0);
        for (std::uint32_t t = 1; t <= 3; ++t) policy_step(t, 0, 0.05, 0.5);
        verdict(msg::VERDICT_DISCARDED, "op1");
        end(Truth{false, false});
        // H
        begin("r3", "v1", 1);
        for (std::uint32_t t = 1; t <= 6; ++t) policy_step(t, 0, 0.05, 0.5);
        verdict(msg::VERDICT_SUCCESS, "r3");
        end(Truth{true, true});
        if (second_round_) {  // G
            begin("r1", "v2", 2);
            for (std::uint32_t t = 1; t <= 5; ++t) policy_step(t, 0, 0.05, 0.5);
            verdict(msg::VERDICT_SUCCESS, "r1");
            end(Truth{true, true});
        }
        // F, unfinished, and a request nobody served
        begin("r3", "v1", 2);
        for (std::uint32_t t = 1; t <= 2; ++t) policy_step(t, 0, 0.05, 0.5);
        request("req-never", -1);
        status("op1", msg::OPERATOR_IDLE, "", 100 * s);  // the recording's last message
        out_.close();
    }

private:
    struct Ref {
        std::string robot_id, version;
        std::uint32_t episode = 0;
        const std::string& robot() const { return robot_id; }
    };

    msg::EpisodeRef episode_ref() const {
        msg::EpisodeRef r;
        r.task("pick_place");
        r.policy_version(ref_.version);
        r.episode(ref_.episode);
        return r;
    }
    std::uint64_t now() { return static_cast<std::uint64_t>(session_t0 + at_); }
    void tick() { at_ += 100 * ms; }

    void begin(const std::string& robot, const std::string& version, std::uint32_t episode) {
        ref_ = {robot, version, episode};
        event(msg::EVENT_EPISODE_START, msg::VERDICT_NONE, robot);
    }
    struct Truth {
        bool policy_would_succeed;
        bool task_done;
    };
    void end(Truth truth) {
        msg::GroundTruth t;
        t.known(true);
        t.policy_would_succeed(truth.policy_would_succeed);
        t.task_done(truth.task_done);
        event(msg::EVENT_EPISODE_END, msg::VERDICT_NONE, ref_.robot(), t);
    }
    void verdict(msg::Verdict v, const std::string& source) { event(msg::EVENT_VERDICT, v, source); }

    void threshold(double delta, double value) {
        msg::ThresholdState t;
        t.task("pick_place");
        t.policy_version("v1");
        t.detector("float");
        t.delta(delta);
        t.has_threshold(true);
        t.threshold(value);
        t.calibration_count(5);
        t.stamp_ns(static_cast<std::int64_t>(now()));
        out_.add(t, now());
        tick();
    }

    void event(msg::EpisodeEventKind kind, msg::Verdict verdict, const std::string& source,
               const msg::GroundTruth& truth = {}) {
        msg::EpisodeEvent e;
        e.truth(truth);
        e.robot_id(ref_.robot());
        e.event_id(fmt_id("ev"));
        e.episode(episode_ref());
        e.kind(kind);
        e.verdict(verdict);
        e.source_id(source);
        e.stamp_ns(static_cast<std::int64_t>(now()));
        out_.add(e, now());
        tick();
    }

    void step(std::uint32_t t, std::uint32_t segment, bool human, double index, double threshold) {
        msg::PolicyEmbedding e;
        e.robot_id(ref_.robot());
        e.episode(episode_ref());
        e.segment(segment);
        e.step(t);
        e.human_control(human);
        e.stamp_ns(static_cast<std::int64_t>(now()));
        e.embedding(std::vector<float>{static_cast<float>(t), 1.0f, static_cast<float>(segment)});
        out_.add(e, now());
        last_embedding_ns_ = e.stamp_ns();
        msg::FloatIndex f;
        f.robot_id(ref_.robot());
        f.episode(episode_ref());
        f.segment(segment);
        f.step(t);
        f.detector("float");
        f.index(index);
        f.has_threshold(true);
        f.threshold(threshold);
        f.latency_us(1000);
        f.stamp_ns(e.stamp_ns() + 1 * ms);
        out_.add(f, now() + 1 * ms);
        tick();
    }
    void policy_step(std::uint32_t t, std::uint32_t segment, double index, double threshold) {
        step(t, segment, false, index, threshold);
    }
    void human_step(std::uint32_t t, std::uint32_t segment, double index, double threshold) {
        step(t, segment, true, index, threshold);
    }

    void alert(std::uint32_t t, std::uint32_t segment, double index, double threshold, std::uint32_t rewind,
               std::int64_t after_embedding) {
        msg::FailureAlert a;
        a.robot_id(ref_.robot());
        a.episode(episode_ref());
        a.segment(segment);
        a.step(t);
        a.detector("float");
        a.index(index);
        a.threshold(threshold);
        a.rewind_step(rewind);
        a.stamp_ns(last_embedding_ns_ + after_embedding);
        out_.add(a, static_cast<std::uint64_t>(a.stamp_ns()));
    }

    // A request now; when wait_ns >= 0, its assignment becomes active that much later.
    void request(const std::string& id, std::int64_t wait_ns) {
        msg::InterventionRequest r;
        r.robot_id(ref_.robot());
        r.request_id(id);
        r.episode(episode_ref());
        r.enqueued_ns(static_cast<std::int64_t>(now()));
        out_.add(r, now());
        if (wait_ns < 0) return;
        msg::Assignment a;
        a.robot_id(ref_.robot());
        a.assignment_id("as-" + id);
        a.request_id(id);
        a.episode(episode_ref());
        a.operator_id(id == "req-b" ? "op1" : "op2");
        a.state(msg::ASSIGNMENT_OFFERED);
        a.stamp_ns(r.enqueued_ns() + 1 * ms);
        out_.add(a, static_cast<std::uint64_t>(a.stamp_ns()));
        a.state(msg::ASSIGNMENT_ACTIVE);
        a.stamp_ns(r.enqueued_ns() + wait_ns);
        out_.add(a, static_cast<std::uint64_t>(a.stamp_ns()));
        tick();
    }

    void status(const std::string& op, msg::OperatorState state, const std::string& robot, std::int64_t at) {
        msg::OperatorStatus st;
        st.operator_id(op);
        st.state(state);
        st.robot_id(robot);
        st.stamp_ns(session_t0 + at);
        out_.add(st, static_cast<std::uint64_t>(session_t0 + at));
    }

    std::string fmt_id(const char* kind) { return std::string(kind) + "-" + std::to_string(++ids_); }

    RecordingBuilder out_;
    bool second_round_ = true;
    Ref ref_;
    std::int64_t at_ = 0;
    std::int64_t last_embedding_ns_ = 0;
    int ids_ = 0;
};

// The known session in a scratch folder, in small chunks so that a cut file keeps some.
inline std::string known_recording(const std::string& name, bool second_round = true) {
    const std::string path = scratch_dir(name) + "/known.mcap";
    mcap::WriterOptions options;
    options.chunk_size = 2048;
    KnownSession session(path, options);
    if (!second_round) session.first_round_only();
    session.write();
    return path;
}

}  // namespace armada::test
