#include "physics.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>

namespace armada::sim::mujoco {

namespace {

constexpr const char* objects_marker = "<!-- armada:objects -->";
constexpr double wall_thickness = 0.006;

std::string rgba(const std::array<double, 3>& bgr) {
    return fmt::format("{:.3f} {:.3f} {:.3f} 1", bgr[2], bgr[1], bgr[0]);
}

std::string body_name(std::size_t k) {
    return fmt::format("object_{}", k);
}

Result<std::string> read_text(const std::filesystem::path& file) {
    std::ifstream in(file);
    if (!in) {
        return Error{fmt::format("cannot read the MuJoCo scene {}", file.string())};
    }
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

std::string rgb(const std::array<double, 3>& bgr) {
    return fmt::format("{:.3f} {:.3f} {:.3f}", bgr[2], bgr[1], bgr[0]);
}

// The start and end (past "/>" or ">") of the scene's <element name="name" ...> tag.
std::optional<std::pair<std::size_t, std::size_t>> find_tag(const std::string& xml, const std::string& element,
                                                            const std::string& name) {
    const std::string opening = "<" + element;
    const std::string named = "name=\"" + name + "\"";
    for (std::size_t at = xml.find(opening); at != std::string::npos; at = xml.find(opening, at + 1)) {
        const std::size_t end = xml.find('>', at);
        if (end == std::string::npos) return std::nullopt;
        const bool this_element = std::isspace(static_cast<unsigned char>(xml[at + opening.size()])) != 0;
        if (this_element && xml.substr(at, end - at).find(named) != std::string::npos) {
            return std::pair{at, end + 1};
        }
    }
    return std::nullopt;
}

// Rewrites the scene's texture and material `name` as the episode draws them.
Result<void> apply_look(std::string& xml, const std::string& texture, const std::string& material,
                        const SurfaceLook& look, const std::string& origin) {
    const auto texture_tag = find_tag(xml, "texture", texture);
    if (!texture_tag) {
        return Error{fmt::format("the MuJoCo scene {} has no <texture name=\"{}\">", origin, texture)};
    }
    std::string tag = fmt::format(
        "<texture name=\"{}\" type=\"2d\" builtin=\"{}\" width=\"64\" height=\"64\" rgb1=\"{}\" rgb2=\"{}\"", texture,
        look.pattern, rgb(look.color1), rgb(look.color2));
    if (look.speckle > 0.0) {
        tag += fmt::format(" mark=\"random\" random=\"{:.3f}\" markrgb=\"{}\"", look.speckle, rgb(look.speckle_color));
    }
    xml.replace(texture_tag->first, texture_tag->second - texture_tag->first, tag + "/>");
    const auto material_tag = find_tag(xml, "material", material);
    if (!material_tag) {
        return Error{fmt::format("the MuJoCo scene {} has no <material name=\"{}\">", origin, material)};
    }
    xml.replace(material_tag->first, material_tag->second - material_tag->first,
                fmt::format("<material name=\"{}\" texture=\"{}\" texrepeat=\"{} {}\"/>", material, texture,
                            look.repeat, look.repeat));
    return success();
}

// MuJoCo's own handler prints warnings to stdout (where `--json` output goes)
// and appends them to MUJOCO_LOG.TXT in the working directory: armada's log
// takes them instead.
void log_mujoco_warning(const char* message) {
    spdlog::warn("MuJoCo: {}", message);
}

// MuJoCo's own error handler exits the process: a robot node would vanish
// mid-episode. Thrown instead, it unwinds through MuJoCo's C frames (they
// carry unwind tables) to the caller, which reports it (SimBackend returns
// it as an error).
[[noreturn]] void throw_mujoco_error(const char* message) {
    throw std::runtime_error(fmt::format("MuJoCo: {}", message));
}

// MuJoCo compiles from files: the episode's scene goes through a virtual
// file system, so nothing is written to disk.
Result<mjModel*> compile(const std::string& xml, const std::string& origin) {
    static std::once_flag handlers;  // every MuJoCo call follows a compile
    std::call_once(handlers, [] {
        mju_user_warning = log_mujoco_warning;
        mju_user_error = throw_mujoco_error;
    });
    // ~2 MB of name tables: not on the stack; its files are freed however the compile ends.
    const auto delete_vfs = [](mjVFS* v) {
        mj_deleteVFS(v);
        delete v;
    };
    std::unique_ptr<mjVFS, decltype(delete_vfs)> vfs(new mjVFS, delete_vfs);
    mj_defaultVFS(vfs.get());
    const char* name = "armada_episode.xml";
    if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0) {
        return Error{"MuJoCo's virtual file system refused the episode scene"};
    }
    const int index = mj_findFileVFS(vfs.get(), name);
    std::memcpy(vfs->filedata[index], xml.data(), xml.size());
    char error[1024] = "";
    mjModel* model = mj_loadXML(name, vfs.get(), error, sizeof(error));
    if (model == nullptr) {
        return Error{
            fmt::format("MuJoCo could not compile the scene {} with this episode's objects: {}", origin, error)};
    }
    return model;
}

Result<int> find(const mjModel* model, mjtObj type, const char* name, const std::string& origin) {
    const int id = mj_name2id(model, type, name);
    if (id < 0) {
        return Error{fmt::format("the MuJoCo scene {} has no {} named '{}'", origin,
                                 mju_type2Str(static_cast<int>(type)), name)};
    }
    return id;
}

}  // namespace

std::string objects_mjcf(const EpisodeScene& scene) {
    std::string xml;
    for (std::size_t k = 0; k < scene.bodies.size(); ++k) {
        const BodySpec& spec = scene.bodies[k];
        const Object& o = spec.object;
        const std::string name = body_name(k);
        const std::string friction = fmt::format("{:.3f} 0.005 0.0001", spec.friction);
        switch (o.kind) {
            case ObjectKind::cube:
            case ObjectKind::distractor:
                xml += fmt::format(
                    "<body name=\"{}\" pos=\"{:.4f} {:.4f} {:.4f}\" euler=\"0 0 {:.4f}\"><freejoint/>"
                    "<geom type=\"box\" size=\"{:.4f} {:.4f} {:.4f}\" mass=\"{:.4f}\" friction=\"{}\" "
                    "condim=\"4\" rgba=\"{}\"/></body>\n",
                    name, o.position.x(), o.position.y(), o.position.z(), o.yaw, o.size.x() / 2, o.size.y() / 2,
                    o.size.z() / 2, spec.mass, friction, rgba(o.color));
                break;
            case ObjectKind::puck:
                xml += fmt::format(
                    "<body name=\"{}\" pos=\"{:.4f} {:.4f} {:.4f}\"><freejoint/>"
                    "<geom type=\"cylinder\" size=\"{:.4f} {:.4f}\" mass=\"{:.4f}\" friction=\"{}\" condim=\"4\" "
                    "rgba=\"{}\"/></body>\n",
                    name, o.position.x(), o.position.y(), o.position.z(), o.size.x() / 2, o.size.z() / 2, spec.mass,
                    friction, rgba(o.color));
                break;
            case ObjectKind::bin: {
                const double hx = o.size.x() / 2;
                const double hy = o.size.y() / 2;
                const double hz = o.size.z() / 2;
                const double t = wall_thickness / 2;
                xml += fmt::format("<body name=\"{}\" pos=\"{:.4f} {:.4f} 0\" euler=\"0 0 {:.4f}\">", name,
                                   o.position.x(), o.position.y(), o.yaw);
                xml += fmt::format("<geom type=\"box\" size=\"{:.4f} {:.4f} {:.4f}\" pos=\"0 0 {:.4f}\" rgba=\"{}\"/>",
                                   hx, hy, t, t, rgba(o.color));
                for (int side : {-1, 1}) {
                    xml += fmt::format(
                        "<geom type=\"box\" size=\"{:.4f} {:.4f} {:.4f}\" pos=\"{:.4f} 0 {:.4f}\" rgba=\"{}\"/>", t, hy,
                        hz, side * (hx - t), hz, rgba(o.color));
                    xml += fmt::format(
                        "<geom type=\"box\" size=\"{:.4f} {:.4f} {:.4f}\" pos=\"0 {:.4f} {:.4f}\" rgba=\"{}\"/>", hx, t,
                        hz, side * (hy - t), hz, rgba(o.color));
                }
                xml += "</body>\n";
                break;
            }
            case ObjectKind::drawer: {
                // The drawer slides out along -y; its frame is the handle's
                // centre. Drawer and cabinet collide with the gripper, never
                // with each other (contype 2, conaffinity 1).
                const auto cabinet_spec = std::find_if(scene.bodies.begin(), scene.bodies.end(), [](const BodySpec& b) {
                    return b.object.kind == ObjectKind::cabinet;
                });
                const Object cabinet =
                    cabinet_spec != scene.bodies.end()
                        ? cabinet_spec->object
                        : Object{ObjectKind::cabinet, o.position, 0.0, Vec3(0.26, 0.24, 0.16), {0.45, 0.6, 0.7}, true};
                const Vec3 box = cabinet.size;
                const double front = 0.03;  // handle to drawer front
                const double hx = box.x() / 2 - 0.015;
                const double depth = box.y() - 0.03;
                const double z0 = -o.position.z();  // the table, in the handle's frame
                const std::string panel = rgba(cabinet.color);
                xml += fmt::format(
                    "<body name=\"{}\" pos=\"{:.4f} {:.4f} {:.4f}\">"
                    "<joint name=\"drawer_slide\" type=\"slide\" axis=\"0 1 0\" range=\"-0.2 0\" damping=\"3\" "
                    "frictionloss=\"{:.3f}\" armature=\"0.05\"/>"
                    "<inertial pos=\"0 {:.4f} {:.4f}\" mass=\"0.6\" diaginertia=\"0.004 0.004 0.004\"/>",
                    name, o.position.x(), o.position.y(), o.position.z(), spec.slide_friction, front + depth / 2,
                    z0 + 0.07);
                const auto part = [&](double sx, double sy, double sz, double px, double py, double pz,
                                      const std::string& colour) {
                    xml += fmt::format(
                        "<geom type=\"box\" size=\"{:.4f} {:.4f} {:.4f}\" pos=\"{:.4f} {:.4f} {:.4f}\" "
                        "contype=\"2\" conaffinity=\"1\" friction=\"{}\" rgba=\"{}\"/>",
                        sx, sy, sz, px, py, pz, friction, colour);
                };
                part(hx, 0.008, 0.055, 0, front, z0 + 0.085, panel);                              // front
                part(hx, depth / 2, 0.004, 0, front + depth / 2, z0 + 0.036, panel);              // bottom
                part(0.004, depth / 2, 0.03, -hx + 0.004, front + depth / 2, z0 + 0.066, panel);  // sides
                part(0.004, depth / 2, 0.03, hx - 0.004, front + depth / 2, z0 + 0.066, panel);
                part(o.size.x() / 2, o.size.y() / 2, o.size.z() / 2, 0, 0, 0, rgba(o.color));  // the handle
                part(0.006, front / 2, 0.006, 0, front / 2, 0.022, rgba(o.color));             // its posts
                part(0.006, front / 2, 0.006, 0, front / 2, -0.022, rgba(o.color));
                xml += "</body>\n";
                break;
            }
            case ObjectKind::cabinet: {
                // Fixed to the table; its open front is where the closed drawer's front sits.
                const double hx = o.size.x() / 2;
                const double hy = o.size.y() / 2;
                const double height = o.size.z();
                const double t = 0.01;
                const Vec3 centre(o.position.x(), o.position.y() + 0.03 + hy, 0.0);
                xml += fmt::format("<body name=\"{}\" pos=\"{:.4f} {:.4f} 0\">", name, centre.x(), centre.y());
                const auto wall = [&](double sx, double sy, double sz, double px, double py, double pz) {
                    xml += fmt::format(
                        "<geom type=\"box\" size=\"{:.4f} {:.4f} {:.4f}\" pos=\"{:.4f} {:.4f} {:.4f}\" "
                        "contype=\"2\" conaffinity=\"1\" rgba=\"{}\"/>",
                        sx, sy, sz, px, py, pz, rgba(o.color));
                };
                wall(hx, hy, t, 0, 0, height - t);                // top
                wall(hx, hy, t, 0, 0, t);                         // floor
                wall(t, hy, height / 2, -hx + t, 0, height / 2);  // sides
                wall(t, hy, height / 2, hx - t, 0, height / 2);
                wall(hx, t, height / 2, 0, hy - t, height / 2);  // back
                xml += "</body>\n";
                break;
            }
            case ObjectKind::goal:
                // A painted region: seen, never touched.
                xml += fmt::format(
                    "<body name=\"{}\" pos=\"{:.4f} {:.4f} 0\"><geom type=\"box\" size=\"{:.4f} {:.4f} 0.0008\" "
                    "pos=\"0 0 0.0008\" contype=\"0\" conaffinity=\"0\" rgba=\"{}\"/></body>\n",
                    name, o.position.x(), o.position.y(), o.size.x() / 2, o.size.y() / 2, rgba(o.color));
                break;
        }
    }
    return xml;
}

Result<std::shared_ptr<const PhysicsModel>> PhysicsModel::build(const EpisodeScene& scene,
                                                                const std::filesystem::path& scene_file) {
    auto text = read_text(scene_file);
    if (!text) {
        return text.error();
    }
    std::string xml = std::move(text).value();
    const std::size_t marker = xml.find(objects_marker);
    if (marker == std::string::npos) {
        return Error{
            fmt::format("the MuJoCo scene {} has no '{}' inside its worldbody", scene_file.string(), objects_marker)};
    }
    xml.replace(marker, std::strlen(objects_marker), objects_mjcf(scene));
    const std::string origin = scene_file.string();
    for (const auto& [name, look] : {std::pair{"table", &scene.table}, std::pair{"floor", &scene.floor}}) {
        if (auto applied = apply_look(xml, std::string(name) + "_texture", name, *look, origin); !applied) {
            return applied.error();
        }
    }
    auto compiled = compile(xml, origin);
    if (!compiled) {
        return compiled.error();
    }
    auto physics = std::shared_ptr<PhysicsModel>(new PhysicsModel());
    physics->model_.reset(compiled.value());
    physics->scene_ = scene;
    physics->scene_file_ = scene_file;
    const mjModel* m = physics->model_.get();

    auto tcp = find(m, mjOBJ_SITE, "tcp", origin);
    auto left_finger = find(m, mjOBJ_ACTUATOR, "left_finger", origin);
    auto right_finger = find(m, mjOBJ_ACTUATOR, "right_finger", origin);
    auto left = find(m, mjOBJ_GEOM, "left_pad", origin);
    auto right = find(m, mjOBJ_GEOM, "right_pad", origin);
    auto side = find(m, mjOBJ_CAMERA, "side", origin);
    auto wrist = find(m, mjOBJ_CAMERA, "wrist", origin);
    auto base = find(m, mjOBJ_BODY, "base", origin);
    auto left_body = find(m, mjOBJ_BODY, "left_finger", origin);
    auto right_body = find(m, mjOBJ_BODY, "right_finger", origin);
    auto table = find(m, mjOBJ_GEOM, "table", origin);
    for (const auto* found :
         {&tcp, &left_finger, &right_finger, &left, &right, &side, &wrist, &base, &left_body, &right_body, &table}) {
        if (!*found) {
            return found->error();
        }
    }
    physics->tcp_site_ = tcp.value();
    physics->finger_actuators_ = {left_finger.value(), right_finger.value()};
    physics->gripper_open_ = m->actuator_ctrlrange[2 * left_finger.value() + 1];
    physics->left_pad_ = left.value();
    physics->right_pad_ = right.value();
    physics->side_camera_ = side.value();
    physics->wrist_camera_ = wrist.value();
    physics->left_finger_body_ = left_body.value();
    physics->right_finger_body_ = right_body.value();
    physics->table_geom_ = table.value();
    // Bodies come after their parents: one pass marks the arm's subtree.
    physics->arm_body_.assign(static_cast<std::size_t>(m->nbody), 0);
    for (int b = 0; b < m->nbody; ++b) {
        physics->arm_body_[static_cast<std::size_t>(b)] =
            b == base.value() || (b > 0 && physics->arm_body_[static_cast<std::size_t>(m->body_parentid[b])] != 0);
    }
    for (int k = 0; k < arm_joints; ++k) {
        const std::string name = fmt::format("j{}", k + 1);
        auto joint = find(m, mjOBJ_JOINT, name.c_str(), origin);
        auto actuator = find(m, mjOBJ_ACTUATOR, name.c_str(), origin);
        auto rate = find(m, mjOBJ_ACTUATOR, (name + "_rate").c_str(), origin);
        for (const auto* found : {&joint, &actuator, &rate}) {
            if (!*found) {
                return found->error();
            }
        }
        const auto index = static_cast<std::size_t>(k);
        physics->arm_qpos_[index] = m->jnt_qposadr[joint.value()];
        physics->arm_dof_[index] = m->jnt_dofadr[joint.value()];
        physics->arm_lower_[index] = m->jnt_range[2 * joint.value()];
        physics->arm_upper_[index] = m->jnt_range[2 * joint.value() + 1];
        physics->arm_actuator_[index] = actuator.value();
        physics->arm_rate_actuator_[index] = rate.value();
    }
    for (std::size_t k = 0; k < scene.bodies.size(); ++k) {
        auto body = find(m, mjOBJ_BODY, body_name(k).c_str(), origin);
        if (!body) {
            return body.error();
        }
        physics->object_body_.push_back(body.value());
        const int joint = m->body_jntadr[body.value()];
        physics->object_qpos_.push_back(joint >= 0 ? m->jnt_qposadr[joint] : -1);
    }
    return std::shared_ptr<const PhysicsModel>(std::move(physics));
}

int PhysicsModel::state_size() const {
    const mjModel* m = model();
    return 1 + m->nq + 2 * m->nv + m->na + m->nu;
}

PhysicsData::PhysicsData(std::shared_ptr<const PhysicsModel> model)
    : model_(std::move(model)), data_(mj_makeData(model_->model())) {
    mj_forward(model_->model(), data_.get());
}

PhysicsData::PhysicsData(const PhysicsData& other)
    : model_(other.model_), data_(mj_copyData(nullptr, other.model(), other.data())) {}

PhysicsData& PhysicsData::operator=(const PhysicsData& other) {
    if (this != &other) {
        if (model_ == other.model_) {
            mj_copyData(data_.get(), model(), other.data());
        } else {
            model_ = other.model_;
            data_.reset(mj_copyData(nullptr, other.model(), other.data()));
        }
    }
    return *this;
}

std::vector<double> PhysicsData::state() const {
    const mjModel* m = model();
    const mjData* d = data();
    std::vector<double> state;
    state.reserve(static_cast<std::size_t>(model_->state_size()));
    state.push_back(d->time);
    state.insert(state.end(), d->qpos, d->qpos + m->nq);
    state.insert(state.end(), d->qvel, d->qvel + m->nv);
    state.insert(state.end(), d->act, d->act + m->na);
    state.insert(state.end(), d->ctrl, d->ctrl + m->nu);
    // The constraint solver starts from the last accelerations: part of the state.
    state.insert(state.end(), d->qacc_warmstart, d->qacc_warmstart + m->nv);
    return state;
}

void PhysicsData::restore(const std::vector<double>& state) {
    const mjModel* m = model();
    mjData* d = data();
    // Nothing of the previous contents may leak into the next step.
    mj_resetData(m, d);
    const double* p = state.data();
    d->time = *p++;
    const auto take = [&p](double* into, int count) {
        std::copy(p, p + count, into);
        p += count;
    };
    take(d->qpos, m->nq);
    take(d->qvel, m->nv);
    take(d->act, m->na);
    take(d->ctrl, m->nu);
    mj_forward(m, d);
    // mj_forward's constraint solve overwrote the warm start (and solved
    // without the gravity compensation a step applies): put back the saved one.
    take(d->qacc_warmstart, m->nv);
}

Eigen::Matrix3d tool_orientation(double yaw) {
    const auto r = rot6d_from_yaw(yaw);
    Eigen::Matrix3d rotation;
    rotation.col(0) = Eigen::Vector3d(r[0], r[1], r[2]);
    rotation.col(1) = Eigen::Vector3d(r[3], r[4], r[5]);
    rotation.col(2) = rotation.col(0).cross(rotation.col(1));
    return rotation;
}

IkResult solve_ik(PhysicsData& scratch, const ArmVector& seed, const Vec3& target, double yaw) {
    constexpr int max_iterations = 60;
    constexpr double damping = 0.03;
    constexpr double orientation_weight = 0.3;  // metres per radian in the error
    constexpr double max_joint_step = 0.25;
    const PhysicsModel& physics = scratch.physics();
    const mjModel* m = scratch.model();
    mjData* d = scratch.data();
    const Eigen::Matrix3d goal = tool_orientation(yaw);
    const int site = physics.tcp_site();
    std::vector<double> jacp(static_cast<std::size_t>(3 * m->nv));
    std::vector<double> jacr(static_cast<std::size_t>(3 * m->nv));
    IkResult result;
    result.joints = seed;
    for (int iteration = 0;; ++iteration) {
        for (int k = 0; k < arm_joints; ++k) {
            d->qpos[physics.arm_qpos(k)] = result.joints(k);
        }
        mj_kinematics(m, d);
        mj_comPos(m, d);
        const Eigen::Vector3d position(d->site_xpos + 3 * site);
        const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> rotation(d->site_xmat + 9 * site);
        Eigen::Matrix<double, 6, 1> error;
        error.head<3>() = target - position;
        Eigen::Vector3d turn = Eigen::Vector3d::Zero();
        for (int c = 0; c < 3; ++c) {
            turn += 0.5 * Eigen::Vector3d(rotation.col(c)).cross(goal.col(c));
        }
        error.tail<3>() = orientation_weight * turn;
        result.position_error = error.head<3>().norm();
        result.orientation_error = turn.norm();
        if ((result.position_error < 2e-4 && result.orientation_error < 2e-3) || iteration == max_iterations) {
            return result;
        }
        mj_jacSite(m, d, jacp.data(), jacr.data(), site);
        Eigen::Matrix<double, 6, arm_joints> jacobian;
        for (int k = 0; k < arm_joints; ++k) {
            const int dof = physics.arm_dof(k);
            for (int r = 0; r < 3; ++r) {
                jacobian(r, k) = jacp[static_cast<std::size_t>(r * m->nv + dof)];
                jacobian(r + 3, k) = orientation_weight * jacr[static_cast<std::size_t>(r * m->nv + dof)];
            }
        }
        const Eigen::Matrix<double, 6, 6> normal =
            jacobian * jacobian.transpose() + damping * damping * Eigen::Matrix<double, 6, 6>::Identity();
        ArmVector step = jacobian.transpose() * normal.ldlt().solve(error);
        const double largest = step.cwiseAbs().maxCoeff();
        if (largest > max_joint_step) {
            step *= max_joint_step / largest;
        }
        for (int k = 0; k < arm_joints; ++k) {
            result.joints(k) = std::clamp(result.joints(k) + step(k), physics.arm_lower(k), physics.arm_upper(k));
        }
    }
}

void advance(PhysicsData& physics, const ArmVector& from, const ArmVector& to, double gripper_target, double seconds) {
    const PhysicsModel& scene = physics.physics();
    const mjModel* m = physics.model();
    mjData* d = physics.data();
    const int steps = std::max(1, static_cast<int>(std::lround(seconds / m->opt.timestep)));
    for (const int finger : scene.finger_actuators()) {
        d->ctrl[finger] = gripper_target;
    }
    for (int k = 0; k < arm_joints; ++k) {
        d->ctrl[scene.arm_rate_actuator(k)] = (to(k) - from(k)) / seconds;
    }
    for (int s = 1; s <= steps; ++s) {
        const double along = static_cast<double>(s) / steps;
        for (int k = 0; k < arm_joints; ++k) {
            d->ctrl[scene.arm_actuator(k)] = from(k) + along * (to(k) - from(k));
        }
        // Gravity compensation as a real arm's controller does it: the bias
        // forces of this state, applied to the arm's joints.
        mj_step1(m, d);
        std::fill(d->qfrc_applied, d->qfrc_applied + m->nv, 0.0);
        for (int k = 0; k < arm_joints; ++k) {
            d->qfrc_applied[scene.arm_dof(k)] = d->qfrc_bias[scene.arm_dof(k)];
        }
        mj_step2(m, d);
    }
    // Poses of the state just reached (mj_step2 leaves those of the step before).
    mj_kinematics(m, d);
}

Vec3 tcp_position(const PhysicsData& physics) {
    return Vec3(physics.data()->site_xpos + 3 * physics.physics().tcp_site());
}

ArmVector arm_joints_now(const PhysicsData& physics) {
    ArmVector q;
    for (int k = 0; k < arm_joints; ++k) {
        q(k) = physics.data()->qpos[physics.physics().arm_qpos(k)];
    }
    return q;
}

bool pinched(const PhysicsData& physics, std::size_t object) {
    const PhysicsModel& scene = physics.physics();
    const mjModel* m = physics.model();
    const mjData* d = physics.data();
    const int body = scene.object_body(object);
    bool left = false;
    bool right = false;
    for (int c = 0; c < d->ncon; ++c) {
        const int g1 = d->contact[c].geom1;
        const int g2 = d->contact[c].geom2;
        const int other1 = m->geom_bodyid[g2] == body ? g1 : (m->geom_bodyid[g1] == body ? g2 : -1);
        left = left || other1 == scene.left_pad();
        right = right || other1 == scene.right_pad();
    }
    return left && right;
}

double collision_force(const PhysicsData& physics, const std::vector<std::size_t>& obstacles, int held) {
    const PhysicsModel& scene = physics.physics();
    const mjModel* m = physics.model();
    // mj_contactForce reads mjData without changing it; its signature is not const.
    mjData* d = const_cast<mjData*>(physics.data());
    const int held_body = held >= 0 ? scene.object_body(static_cast<std::size_t>(held)) : -1;
    const auto obstacle = [&](int geom) {
        const int body = m->geom_bodyid[geom];
        return std::any_of(obstacles.begin(), obstacles.end(),
                           [&](std::size_t k) { return scene.object_body(k) == body; });
    };
    double hardest = 0.0;
    for (int c = 0; c < d->ncon; ++c) {
        const mjContact& contact = d->contact[c];
        for (const auto& [mover, other] : {std::pair{contact.geom1, contact.geom2}, {contact.geom2, contact.geom1}}) {
            const int body = m->geom_bodyid[mover];
            const bool arm = scene.arm_body(body);
            const bool hit = (obstacle(other) && (arm || body == held_body)) ||
                             (other == scene.table_geom() && arm && !scene.finger_body(body));
            if (hit) {
                mjtNum force[6];
                mj_contactForce(m, d, c, force);
                hardest = std::max(hardest, static_cast<double>(force[0]));
            }
        }
    }
    return hardest;
}

}  // namespace armada::sim::mujoco
