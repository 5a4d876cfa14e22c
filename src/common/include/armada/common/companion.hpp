#pragma once

// Modules armada ships beside its executable (lib/armada/*.so, found from the
// executable's folder in a build tree as in an installation): the window apps
// and LibTorch's side of the learned policy. They are loaded on first use, so
// that a host without their libraries (a robot PC) runs everything else, and
// kept loaded. A module's entry returns a table whose first member is the ABI
// stamp, module_abi() of the build that made it.

#include "armada/common/result.hpp"

namespace armada {

struct Companion {
    const char* file;          // armada-console.so
    const char* entry_symbol;  // its extern "C" function returning the table
    const char* what;          // "the window apps", for the errors
    const char* package;       // the Debian package that installs it
    const char* deps_set;      // deploy/install-deps.sh's set of the libraries it loads
};

// This build's stamp: modules from another build are refused.
const char* module_abi();

// The table, or an Error that says what to install when the module is
// missing, cannot load (a library it needs is absent) or is from another build.
Result<const void*> load_companion(const Companion& companion);

}  // namespace armada
