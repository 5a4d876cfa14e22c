#include "armada/common/companion.hpp"

#include <dlfcn.h>
#include <fmt/format.h>

#include <filesystem>
#include <string>

#include "executable_dir.hpp"

namespace armada {

namespace fs = std::filesystem;

namespace {

// Every table begins with its stamp.
struct Stamped {
    const char* abi;
};

// Where the modules are looked for: ARMADA_MODULE_DIR_FROM_BIN from the executable's folder.
Result<fs::path> companion_dir() {
    std::error_code error;
    const fs::path bin = executable_dir(error);
    if (error) {
        return Error{fmt::format("cannot tell where this executable is (/proc/self/exe: {})", error.message())};
    }
    return (bin / ARMADA_MODULE_DIR_FROM_BIN).lexically_normal();
}

}  // namespace

const char* module_abi() {
    return ARMADA_MODULE_ABI;
}

Result<const void*> load_companion(const Companion& companion) {
    const auto dir = companion_dir();
    if (!dir) {
        return Error{fmt::format("cannot find {}: {}", companion.what, dir.error().message)};
    }
    const fs::path path = dir.value() / companion.file;
    std::error_code error;
    if (!fs::exists(path, error)) {
        return Error{
            fmt::format("{}: not installed here ({} is missing): install the {} package, or build armada "
                        "from source",
                        companion.what, path.string(), companion.package)};
    }
    void* library = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (library == nullptr) {
        return Error{
            fmt::format("cannot load {}: {} (a library it needs is missing: `bash deploy/install-deps.sh {}` "
                        "or the {} package installs them)",
                        companion.what, dlerror(), companion.deps_set, companion.package)};
    }
    using Entry = const Stamped* (*)();
    const auto entry = reinterpret_cast<Entry>(dlsym(library, companion.entry_symbol));
    if (entry == nullptr) {
        return Error{fmt::format("{} is not armada's module for {} (no {})", path.string(), companion.what,
                                 companion.entry_symbol)};
    }
    const Stamped* table = entry();
    if (std::string(table->abi) != module_abi()) {
        return Error{fmt::format("{} is from another armada build ({}, this one is {}): install one version of both",
                                 path.string(), table->abi, module_abi())};
    }
    return static_cast<const void*>(table);
}

}  // namespace armada
