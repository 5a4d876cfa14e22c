#pragma once

// Robot backend "plugin": a shared library implementing RobotBackend
// (backend.hpp), loaded by path (robot.yaml plugin.path) with dlopen.
//
// The ABI is C++: the plugin hands the node a RobotBackend object whose
// virtual functions the node calls. So a plugin must be built against the
// headers of the armada release that loads it, with the same compiler family
// and standard library (GCC's libstdc++ on Debian 12); the node checks the
// stamp armada_backend_plugin_abi() returns and refuses any other. Write the
// plugin with ARMADA_BACKEND_PLUGIN(Type), where Type derives from
// RobotBackend and has
//
//   static armada::Result<std::unique_ptr<Type>> create(const armada::robot::PluginContext&);
//
// examples/backend_plugin is a complete one, built against an installed armada.
// A plugin's calls run on the node's control thread; an exception escaping
// one is caught and counted as a failed call (the arm holds), never fatal;
// while state() throws, move() is not called.

#include <cstddef>
#include <memory>
#include <string>

#include "armada/robot/backend.hpp"

// Bumped whenever RobotBackend, PluginContext or the types they use change.
#define ARMADA_BACKEND_PLUGIN_ABI_VERSION 1

#define ARMADA_BACKEND_PLUGIN_STRINGIFY_(x) #x
#define ARMADA_BACKEND_PLUGIN_STRINGIFY(x) ARMADA_BACKEND_PLUGIN_STRINGIFY_(x)
// What must be equal on both sides: the interface version and std::string's layout.
#define ARMADA_BACKEND_PLUGIN_ABI                      \
    "armada-backend-" ARMADA_BACKEND_PLUGIN_STRINGIFY( \
        ARMADA_BACKEND_PLUGIN_ABI_VERSION) "/cxx11-abi-" ARMADA_BACKEND_PLUGIN_STRINGIFY(_GLIBCXX_USE_CXX11_ABI)

namespace armada::robot {

struct PluginContext {
    std::string robot_id;
    std::string task;
    std::string config_yaml;  // robot.yaml plugin.config as YAML text (empty when none)
    double control_period_s = 0.1;
};

}  // namespace armada::robot

extern "C" {
// The stamp the plugin was built with (ARMADA_BACKEND_PLUGIN_ABI).
const char* armada_backend_plugin_abi();
// A new backend, or null with why in `error` (error_size bytes, NUL-terminated).
armada::robot::RobotBackend* armada_backend_plugin_create(const armada::robot::PluginContext* context, char* error,
                                                          std::size_t error_size);
void armada_backend_plugin_destroy(armada::robot::RobotBackend* backend);
}

#define ARMADA_BACKEND_PLUGIN(Type)                                                                              \
    extern "C" __attribute__((visibility("default"))) const char* armada_backend_plugin_abi() {                  \
        return ARMADA_BACKEND_PLUGIN_ABI;                                                                        \
    }                                                                                                            \
    extern "C" __attribute__((visibility("default"))) armada::robot::RobotBackend* armada_backend_plugin_create( \
        const armada::robot::PluginContext* context, char* error, std::size_t error_size) {                      \
        std::string why;                                                                                         \
        try {                                                                                                    \
            auto created = Type::create(*context);                                                               \
            if (created) return std::move(created).value().release();                                            \
            why = created.error().message;                                                                       \
        } catch (const std::exception& e) {                                                                      \
            why = e.what();                                                                                      \
        }                                                                                                        \
        if (error_size > 0) {                                                                                    \
            const std::size_t n = why.size() < error_size - 1 ? why.size() : error_size - 1;                     \
            why.copy(error, n);                                                                                  \
            error[n] = '\0';                                                                                     \
        }                                                                                                        \
        return nullptr;                                                                                          \
    }                                                                                                            \
    extern "C" __attribute__((visibility("default"))) void armada_backend_plugin_destroy(                        \
        armada::robot::RobotBackend* backend) {                                                                  \
        delete backend;                                                                                          \
    }
