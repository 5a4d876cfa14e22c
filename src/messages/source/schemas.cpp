#include "armada/messages/schemas.hpp"

#include <algorithm>
#include <set>
#include <string_view>
#include <utility>
#include <vector>

namespace armada::messages {

const std::vector<std::pair<std::string_view, std::string_view>>& idl_files();  // generated

namespace {

std::string_view idl_text(std::string_view stem) {
    for (const auto& [name, text] : idl_files()) {
        if (name == stem) {
            return text;
        }
    }
    return {};
}

// `stem`'s text with its #include "x.idl" lines replaced by x's text (each file once, included first).
void append_expanded(std::string_view stem, std::set<std::string, std::less<>>& done, std::string& out) {
    if (!done.insert(std::string(stem)).second) {
        return;
    }
    const std::string_view text = idl_text(stem);
    std::string body;
    for (std::size_t at = 0; at < text.size();) {
        const std::size_t end = std::min(text.find('\n', at), text.size());
        const std::string_view line = text.substr(at, end - at);
        if (line.rfind("#include", 0) == 0) {
            const std::size_t open = line.find('"');
            const std::size_t dot = line.find(".idl\"");
            if (open != std::string_view::npos && dot != std::string_view::npos && dot > open) {
                append_expanded(line.substr(open + 1, dot - open - 1), done, out);
            }
        } else {
            body.append(line).push_back('\n');
        }
        at = end + 1;
    }
    out += body + '\n';
}

}  // namespace

std::string schema_text(const std::string& type_name) {
    const std::string short_name = type_name.substr(type_name.rfind(':') + 1);
    // One document: the type's file with what it includes written out before it.
    for (const auto& [stem, text] : idl_files()) {
        if (text.find("struct " + short_name + " {") != std::string_view::npos) {
            std::set<std::string, std::less<>> done;
            std::string document;
            append_expanded(stem, done, document);
            return document;
        }
    }
    return std::string(idl_text("common"));
}

}  // namespace armada::messages
