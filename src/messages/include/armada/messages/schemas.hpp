#pragma once

// The IDL this build was compiled from, as text: the recorder stores it as
// each MCAP channel's omgidl schema, and a reader of recordings compares it
// with what a file holds (the types are final: a changed struct changes the
// wire layout, so a recording of another IDL cannot be decoded by this build).

#include <string>

namespace armada::messages {

// The IDL document of `type_name` (e.g. "armada::msg::Observation"): its
// file with every file it includes written out before it.
std::string schema_text(const std::string& type_name);

}  // namespace armada::messages
