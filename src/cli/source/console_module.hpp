#pragma once

#include "armada/console/module.hpp"

namespace armada::cli {

// The window apps' module (armada/console/module.hpp), loaded once, when a
// window can open here: an Error saying what to install, or naming the
// missing display and what to do `instead`.
Result<const console::ModuleEntry*> window_module(const char* instead);

}  // namespace armada::cli
