#include "console_module.hpp"

#include <fmt/format.h>

#include <cstdlib>

namespace armada::cli {

Result<const console::ModuleEntry*> window_module(const char* instead) {
    static const Result<const void*> table = load_companion(console::companion);
    if (!table) {
        return table.error();
    }
    const auto set = [](const char* name) {
        const char* value = std::getenv(name);
        return value != nullptr && *value != '\0';
    };
    if (!set("DISPLAY") && !set("WAYLAND_DISPLAY")) {
        return Error{fmt::format("no display (DISPLAY is not set): {}", instead)};
    }
    return static_cast<const console::ModuleEntry*>(table.value());
}

}  // namespace armada::cli
