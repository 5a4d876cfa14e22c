// `import armada`: what a policy process or an arm driver written in Python
// needs to join a fleet (docs/connect-your-robot.md). The participant is
// armada's own (its profiles, QoS and checked types); Fast DDS's threads only
// touch C++ state, and every wait releases the GIL.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <fmt/format.h>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>

#include "armada/common/clock.hpp"
#include "armada/common/first_error.hpp"
#include "armada/dds/participant.hpp"
#include "armada/messages/episodes.hpp"
#include "armada/messages/images.hpp"

namespace py = pybind11;
namespace fdds = eprosima::fastdds::dds;

namespace armada::python {

namespace {

using Image = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>;
using Floats = py::array_t<float, py::array::c_style | py::array::forcecast>;

template <class T>
T value_or_raise(Result<T> result) {
    if (!result) throw std::runtime_error(result.error().message);
    return std::move(result).value();
}

void raise_if_failed(const Result<void>& result) {
    if (!result) throw std::runtime_error(result.error().message);
}

py::object to_numpy(const cv::Mat& bgr) {
    if (bgr.empty()) return py::none();
    Image out({bgr.rows, bgr.cols, 3});
    const cv::Mat continuous = bgr.isContinuous() ? bgr : bgr.clone();
    std::memcpy(out.mutable_data(), continuous.data, static_cast<std::size_t>(bgr.rows) * bgr.cols * 3);
    return out;
}

cv::Mat from_numpy(const Image& image, const char* what) {
    if (image.ndim() != 3 || image.shape(2) != 3) {
        throw py::value_error(fmt::format("{}: expected an H x W x 3 uint8 BGR image", what));
    }
    // Wraps the caller's pixels: encoded before this returns.
    return cv::Mat(static_cast<int>(image.shape(0)), static_cast<int>(image.shape(1)), CV_8UC3,
                   const_cast<std::uint8_t*>(image.data()));
}

template <std::size_t N>
std::array<double, N> vector_of(const std::vector<double>& values, const char* what) {
    if (values.size() != N)
        throw py::value_error(fmt::format("{}: expected {} numbers, got {}", what, N, values.size()));
    std::array<double, N> out{};
    std::copy(values.begin(), values.end(), out.begin());
    return out;
}

// The newest sample of one robot not handed out before, waited for.
template <class T, class Key>
class Newest {
public:
    explicit Newest(Key (*key_of)(const T&)) : key_of_(key_of) {}

    void put(const T& sample) {
        std::lock_guard lock(mutex_);
        if (given_ && key_of_(sample) == *given_) return;
        sample_ = sample;
        changed_.notify_all();
    }
    std::optional<T> wait(double timeout_s) {
        std::unique_lock lock(mutex_);
        if (!changed_.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return sample_.has_value(); })) {
            return std::nullopt;
        }
        std::optional<T> out = std::move(sample_);
        sample_.reset();
        given_ = key_of_(*out);
        return out;
    }

private:
    Key (*key_of_)(const T&);
    std::mutex mutex_;
    std::condition_variable changed_;
    std::optional<T> sample_;
    std::optional<Key> given_;
};

using messages::StepKey;
StepKey observation_key(const msg::Observation& o) {
    return messages::step_key(o.episode(), o.segment(), o.step());
}
std::uint64_t command_key(const msg::ArmCommand& c) {
    return c.seq();
}

const char* mode_name(msg::RobotMode mode) {
    switch (mode) {
        case msg::MODE_IDLE: return "idle";
        case msg::MODE_POLICY: return "policy";
        case msg::MODE_REWINDING: return "rewinding";
        case msg::MODE_WAITING_FOR_OPERATOR: return "waiting_for_operator";
        case msg::MODE_SCENE_RESET: return "scene_reset";
        case msg::MODE_TELEOP: return "teleop";
        case msg::MODE_HOLDING: return "holding";
        case msg::MODE_EPISODE_DONE: return "episode_done";
        case msg::MODE_FAULT: return "fault";
    }
    return "unknown";
}

}  // namespace

class Participant {
public:
    // robot_id: the robot this process acts for, whose partition it writes in (docs/deploy.md).
    Participant(int domain_id, const std::string& profile, const std::string& name, const std::string& robot_id)
        : participant_(value_or_raise(dds::Participant::create(
              {.domain_id = domain_id,
               .profile = profile,
               .name = name,
               .writes_in = robot_id.empty() ? std::string() : dds::robot_partition(robot_id)}))) {}
    const std::shared_ptr<dds::Participant>& get() const { return participant_; }
    int domain_id() const { return participant_->domain_id(); }

private:
    std::shared_ptr<dds::Participant> participant_;
};

// What a policy acts on: one Observation, its images decoded.
struct Observation {
    msg::Observation message;
    py::object side, wrist;  // H x W x 3 uint8 BGR, or None when a camera's frame did not decode
};

// An operator drove the step that led here (ARMADA's action mode 3): FLOAT never rewinds through it.
bool human_step(const Observation& o) {
    return o.message.action_mode() == 3;
}

class PolicyLink {
public:
    PolicyLink(const Participant& participant, std::string robot_id)
        : robot_id_(std::move(robot_id)), observations_(&observation_key) {
        const auto& p = participant.get();
        dds::ReaderOptions<msg::Observation> observation_options;
        // Reliable: every step's first Observation counts for the policy.
        observation_options.adjust_qos = [](fdds::DataReaderQos& qos) {
            qos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
        };
        observation_options.on_sample = [this](const msg::Observation& o, const fdds::SampleInfo& info) {
            if (info.valid_data && o.robot_id() == robot_id_) observations_.put(o);
        };
        dds::ReaderOptions<msg::RobotState> state_options;
        state_options.on_sample = [this](const msg::RobotState& s, const fdds::SampleInfo& info) {
            if (!info.valid_data || s.robot_id() != robot_id_) return;
            std::lock_guard lock(mutex_);
            state_ = s;
        };
        dds::ReaderOptions<msg::FailureAlert> alert_options;
        alert_options.on_sample = [this](const msg::FailureAlert& a, const fdds::SampleInfo& info) {
            if (!info.valid_data || a.robot_id() != robot_id_) return;
            std::lock_guard lock(mutex_);
            alerts_.push_back(a);
            if (alerts_.size() > 1000) alerts_.pop_front();
        };
        auto observations = p->create_reader<msg::Observation>(std::move(observation_options));
        auto states = p->create_reader<msg::RobotState>(std::move(state_options));
        auto alerts = p->create_reader<msg::FailureAlert>(std::move(alert_options));
        auto embeddings = p->create_writer<msg::PolicyEmbedding>();
        auto actions = p->create_writer<msg::PolicyAction>();
        raise_if_failed(first_error(observations, states, alerts, embeddings, actions));
        observation_reader_.emplace(std::move(observations).value());
        state_reader_.emplace(std::move(states).value());
        alert_reader_.emplace(std::move(alerts).value());
        embedding_writer_.emplace(std::move(embeddings).value());
        action_writer_.emplace(std::move(actions).value());
    }
    ~PolicyLink() {
        observation_reader_.reset();
        state_reader_.reset();
        alert_reader_.reset();
    }

    std::optional<Observation> wait_observation(double timeout_s) {
        std::optional<msg::Observation> o;
        {
            py::gil_scoped_release release;
            o = observations_.wait(timeout_s);
        }
        if (!o) return std::nullopt;
        Observation out{std::move(*o), py::none(), py::none()};
        if (auto side = messages::decode_image(out.message.side_cam(), "observation.side_cam")) {
            out.side = to_numpy(*side);
        }
        if (auto wrist = messages::decode_image(out.message.wrist_cam(), "observation.wrist_cam")) {
            out.wrist = to_numpy(*wrist);
        }
        return out;
    }

    void publish_action(const Observation& o, const std::vector<double>& displacement, double gripper) {
        msg::PolicyAction a;
        a.robot_id(robot_id_);
        a.episode(o.message.episode());
        a.segment(o.message.segment());
        a.step(o.message.step());
        a.displacement(vector_of<3>(displacement, "displacement"));
        a.gripper(static_cast<float>(gripper));
        a.stamp_ns(now_ns());
        raise_if_failed(action_writer_->write(a));
    }

    void publish_embedding(const Observation& o, const Floats& embedding, const std::optional<Floats>& samples,
                           std::optional<bool> human_control) {
        if (o.message.step() == 0) {
            throw py::value_error(
                "step 0 has no embedding: FLOAT's steps start at 1 (the view after the first action)");
        }
        if (embedding.ndim() != 1 || embedding.size() == 0 || embedding.size() > msg::EMBEDDING_DIM_MAX) {
            throw py::value_error(
                fmt::format("embedding: expected 1 to {} floats in one dimension", msg::EMBEDDING_DIM_MAX));
        }
        msg::PolicyEmbedding e;
        e.robot_id(robot_id_);
        e.episode(o.message.episode());
        e.segment(o.message.segment());
        e.step(o.message.step());
        e.human_control(human_control.value_or(human_step(o)));
        e.stamp_ns(now_ns());
        e.embedding(std::vector<float>(embedding.data(), embedding.data() + embedding.size()));
        if (samples) {
            if (samples->ndim() != 3 || samples->size() > msg::ACTION_SAMPLES_MAX) {
                throw py::value_error(
                    fmt::format("action_samples: expected count x horizon x dim floats, at most {} in all",
                                msg::ACTION_SAMPLES_MAX));
            }
            e.action_samples(std::vector<float>(samples->data(), samples->data() + samples->size()));
            e.action_sample_count(static_cast<std::uint16_t>(samples->shape(0)));
            e.action_horizon(static_cast<std::uint16_t>(samples->shape(1)));
            e.action_dim(static_cast<std::uint16_t>(samples->shape(2)));
        }
        raise_if_failed(embedding_writer_->write(e));
    }

    py::object state() {
        std::lock_guard lock(mutex_);
        if (!state_) return py::none();
        const auto& s = *state_;
        py::dict d;
        d["mode"] = mode_name(s.mode());
        d["task"] = s.episode().task().to_string();
        d["policy_version"] = s.episode().policy_version().to_string();
        d["episode"] = s.episode().episode();
        d["segment"] = s.segment();
        d["step"] = s.step();
        d["position"] = std::vector<double>(s.ee_pose().position().begin(), s.ee_pose().position().end());
        d["gripper"] = s.gripper();
        d["operator_id"] = s.operator_id().to_string();
        d["stamp_ns"] = s.stamp_ns();
        return d;
    }

    py::list alerts() {
        std::deque<msg::FailureAlert> taken;
        {
            std::lock_guard lock(mutex_);
            taken.swap(alerts_);
        }
        py::list out;
        for (const auto& a : taken) {
            py::dict d;
            d["episode"] = a.episode().episode();
            d["segment"] = a.segment();
            d["step"] = a.step();
            d["detector"] = a.detector().to_string();
            d["index"] = a.index();
            d["threshold"] = a.threshold();
            d["rewind_step"] = a.rewind_step();
            d["stamp_ns"] = a.stamp_ns();
            out.append(std::move(d));
        }
        return out;
    }

    bool wait_for_robot(double timeout_s) {
        py::gil_scoped_release release;
        return observation_reader_->wait_for_matched(
            1, std::chrono::milliseconds(static_cast<std::int64_t>(timeout_s * 1000)));
    }

private:
    std::string robot_id_;
    Newest<msg::Observation, StepKey> observations_;
    std::mutex mutex_;
    std::optional<msg::RobotState> state_;
    std::deque<msg::FailureAlert> alerts_;
    std::optional<dds::Reader<msg::Observation>> observation_reader_;
    std::optional<dds::Reader<msg::RobotState>> state_reader_;
    std::optional<dds::Reader<msg::FailureAlert>> alert_reader_;
    std::optional<dds::Writer<msg::PolicyEmbedding>> embedding_writer_;
    std::optional<dds::Writer<msg::PolicyAction>> action_writer_;
};

class DriverLink {
public:
    DriverLink(const Participant& participant, std::string robot_id)
        : robot_id_(std::move(robot_id)), commands_(&command_key) {
        const auto& p = participant.get();
        dds::ReaderOptions<msg::ArmCommand> command_options;
        command_options.on_sample = [this](const msg::ArmCommand& c, const fdds::SampleInfo& info) {
            if (info.valid_data && c.robot_id() == robot_id_) commands_.put(c);
        };
        auto commands = p->create_reader<msg::ArmCommand>(std::move(command_options));
        auto states = p->create_writer<msg::ArmState>();
        auto frames = p->create_writer<msg::CameraFrames>();
        raise_if_failed(first_error(commands, states, frames));
        command_reader_.emplace(std::move(commands).value());
        state_writer_.emplace(std::move(states).value());
        frames_writer_.emplace(std::move(frames).value());
    }
    ~DriverLink() { command_reader_.reset(); }

    void publish_state(const std::vector<double>& position, const std::vector<double>& rot6d, double gripper,
                       const std::optional<std::vector<double>>& wrench, const std::string& fault) {
        msg::ArmState s;
        s.robot_id(robot_id_);
        s.seq(++state_seq_);
        s.stamp_ns(now_ns());
        msg::EePose pose;
        pose.position(vector_of<3>(position, "position"));
        pose.rot6d(vector_of<6>(rot6d, "rot6d"));
        s.ee_pose(pose);
        s.gripper(static_cast<float>(gripper));
        if (wrench) s.wrench(vector_of<6>(*wrench, "wrench"));
        s.fault(!fault.empty());
        s.fault_reason(fault.substr(0, 255));
        raise_if_failed(state_writer_->write(s));
    }

    void publish_frames(const Image& side, const Image& wrist, int jpeg_quality) {
        if (jpeg_quality < 0 || jpeg_quality > 100) throw py::value_error("jpeg_quality: 1-100, or 0 for PNG");
        msg::CameraFrames f;
        f.robot_id(robot_id_);
        f.seq(++frames_seq_);
        f.stamp_ns(now_ns());
        f.side_cam(messages::encode_image(from_numpy(side, "side"), jpeg_quality));
        f.wrist_cam(messages::encode_image(from_numpy(wrist, "wrist"), jpeg_quality));
        if (f.side_cam().data().size() > msg::IMAGE_BYTES_MAX || f.wrist_cam().data().size() > msg::IMAGE_BYTES_MAX) {
            throw py::value_error(
                fmt::format("a coded frame exceeds IMAGE_BYTES_MAX ({} bytes): lower jpeg_quality "
                            "or the resolution",
                            msg::IMAGE_BYTES_MAX));
        }
        raise_if_failed(frames_writer_->write(f));
    }

    py::object wait_command(double timeout_s) {
        std::optional<msg::ArmCommand> c;
        {
            py::gil_scoped_release release;
            c = commands_.wait(timeout_s);
        }
        if (!c) return py::none();
        py::dict d;
        d["seq"] = c->seq();
        d["stamp_ns"] = c->stamp_ns();
        d["position"] = std::vector<double>(c->position().begin(), c->position().end());
        d["gripper"] = c->gripper();
        d["period_s"] = c->period_s();
        return d;
    }

private:
    std::string robot_id_;
    Newest<msg::ArmCommand, std::uint64_t> commands_;
    std::uint64_t state_seq_ = 0;
    std::uint64_t frames_seq_ = 0;
    std::optional<dds::Reader<msg::ArmCommand>> command_reader_;
    std::optional<dds::Writer<msg::ArmState>> state_writer_;
    std::optional<dds::Writer<msg::CameraFrames>> frames_writer_;
};

}  // namespace armada::python

PYBIND11_MODULE(armada, m) {
    using namespace armada::python;
    m.doc() = "armada: join a fleet as a policy process or an arm driver (docs/connect-your-robot.md)";
    m.attr("__version__") = ARMADA_VERSION;

    py::class_<Participant>(m, "Participant", "A DDS participant with armada's profiles and QoS")
        .def(py::init<int, const std::string&, const std::string&, const std::string&>(), py::arg("domain_id") = 0,
             py::arg("profile") = "loopback", py::arg("name") = "armada python", py::arg("robot_id") = "",
             "robot_id: the robot this process acts for (its DDS partition; required with DDS Security)")
        .def_property_readonly("domain_id", &Participant::domain_id);

    py::class_<Observation>(m, "Observation", "One step's Observation of a robot")
        .def_property_readonly("robot_id", [](const Observation& o) { return o.message.robot_id().to_string(); })
        .def_property_readonly("task", [](const Observation& o) { return o.message.episode().task().to_string(); })
        .def_property_readonly("policy_version",
                               [](const Observation& o) { return o.message.episode().policy_version().to_string(); })
        .def_property_readonly("episode", [](const Observation& o) { return o.message.episode().episode(); })
        .def_property_readonly("segment", [](const Observation& o) { return o.message.segment(); })
        .def_property_readonly("step", [](const Observation& o) { return o.message.step(); })
        .def_property_readonly("stamp_ns", [](const Observation& o) { return o.message.stamp_ns(); })
        .def_property_readonly("position",
                               [](const Observation& o) {
                                   const auto& p = o.message.ee_pose().position();
                                   return std::vector<double>(p.begin(), p.end());
                               })
        .def_property_readonly("rot6d",
                               [](const Observation& o) {
                                   const auto& r = o.message.ee_pose().rot6d();
                                   return std::vector<double>(r.begin(), r.end());
                               })
        .def_property_readonly("gripper", [](const Observation& o) { return o.message.gripper(); })
        .def_property_readonly("human_control", &human_step)
        .def_readonly("side", &Observation::side)
        .def_readonly("wrist", &Observation::wrist);

    py::class_<PolicyLink>(m, "PolicyLink", "A policy process's side of one robot (robot policy.kind: external)")
        .def(py::init<const Participant&, std::string>(), py::arg("participant"), py::arg("robot_id"),
             py::keep_alive<1, 2>())
        .def("wait_observation", &PolicyLink::wait_observation, py::arg("timeout_s") = 1.0,
             "The newest Observation of a step not returned before, or None after timeout_s")
        .def("publish_action", &PolicyLink::publish_action, py::arg("observation"), py::arg("displacement"),
             py::arg("gripper"), "The action for this Observation: end-effector displacement (m) and gripper (0-1)")
        .def("publish_embedding", &PolicyLink::publish_embedding, py::arg("observation"), py::arg("embedding"),
             py::arg("action_samples") = py::none(), py::arg("human_control") = py::none(),
             "FLOAT's input for this Observation's step (1 and later); action_samples: count x horizon x dim; "
             "human_control: the observation's own unless given")
        .def("state", &PolicyLink::state, "The robot's newest RobotState as a dict, or None")
        .def("alerts", &PolicyLink::alerts, "The FailureAlerts for this robot since the last call")
        .def("wait_for_robot", &PolicyLink::wait_for_robot, py::arg("timeout_s") = 10.0,
             "Whether the robot node's observations are matched within timeout_s");

    py::class_<DriverLink>(m, "DriverLink", "An arm driver's side of one robot (robot backend: external)")
        .def(py::init<const Participant&, std::string>(), py::arg("participant"), py::arg("robot_id"),
             py::keep_alive<1, 2>())
        .def("publish_state", &DriverLink::publish_state, py::arg("position"),
             py::arg("rot6d") = std::vector<double>{1, 0, 0, 0, 1, 0}, py::arg("gripper") = 0.0,
             py::arg("wrench") = py::none(), py::arg("fault") = "",
             "The arm's pose (m, base frame), gripper (0-1) and wrench; a non-empty fault stops the node")
        .def("publish_frames", &DriverLink::publish_frames, py::arg("side"), py::arg("wrist"),
             py::arg("jpeg_quality") = 90, "Both cameras' frames, H x W x 3 uint8 BGR")
        .def("wait_command", &DriverLink::wait_command, py::arg("timeout_s") = 0.2,
             "The newest ArmCommand not returned before as a dict, or None after timeout_s: then hold still");
}
