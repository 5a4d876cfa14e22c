#include "armada/config/yaml_reader.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "armada/common/input_file.hpp"

namespace armada::config {

namespace {

template <class T>
std::string_view type_name();
template <>
std::string_view type_name<int>() {
    return "an integer";
}
template <>
std::string_view type_name<std::int64_t>() {
    return "an integer";
}
template <>
std::string_view type_name<double>() {
    return "a number";
}
template <>
std::string_view type_name<bool>() {
    return "true or false";
}
template <>
std::string_view type_name<std::string>() {
    return "a string";
}

std::string describe(const YAML::Node& node) {
    if (node.IsNull()) {
        return "nothing (null)";
    }
    if (node.IsScalar()) {
        return "'" + node.Scalar() + "'";
    }
    if (node.IsSequence()) {
        return "a list";
    }
    return "a mapping";
}

}  // namespace

std::string Issue::to_string() const {
    std::string location = file;
    if (line > 0) {
        location += fmt::format(":{}:{}", line, column);
    }
    if (key.empty()) {
        return fmt::format("{}: {}", location, message);
    }
    return fmt::format("{}: {}: {}", location, key, message);
}

std::string Issues::to_string() const {
    std::string text;
    for (const auto& issue : issues_) {
        if (!text.empty()) {
            text += '\n';
        }
        text += issue.to_string();
    }
    return text;
}

Check<double> in_range(double low, double high) {
    return [low, high](const double& value) -> std::optional<std::string> {
        if (!std::isfinite(value) || value < low || value > high) {
            return fmt::format("must be between {} and {}, got {}", low, high, value);
        }
        return std::nullopt;
    };
}

Check<int> in_range(int low, int high) {
    return [low, high](const int& value) -> std::optional<std::string> {
        if (value < low || value > high) {
            return fmt::format("must be between {} and {}, got {}", low, high, value);
        }
        return std::nullopt;
    };
}

Check<double> positive() {
    return [](const double& value) -> std::optional<std::string> {
        if (!std::isfinite(value) || value <= 0.0) {
            return fmt::format("must be a positive number, got {}", value);
        }
        return std::nullopt;
    };
}

Check<std::string> one_of(std::initializer_list<std::string_view> choices) {
    return one_of(std::vector<std::string_view>(choices));
}

Check<std::string> one_of(const std::vector<std::string_view>& choices) {
    std::vector<std::string> options(choices.begin(), choices.end());
    return [options](const std::string& value) -> std::optional<std::string> {
        if (std::find(options.begin(), options.end(), value) != options.end()) {
            return std::nullopt;
        }
        return fmt::format("must be one of {}, got '{}'", fmt::join(options, ", "), value);
    };
}

Check<std::string> identifier() {
    return [](const std::string& value) -> std::optional<std::string> {
        constexpr std::size_t max_length = 64;
        if (value.empty() || value.size() > max_length) {
            return fmt::format("must be 1 to {} characters long, got {}", max_length, value.size());
        }
        const bool valid = std::all_of(value.begin(), value.end(), [](char c) {
            return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
                   c == '.';
        });
        if (!valid) {
            return fmt::format("may hold only letters, digits, '_', '-' and '.', got '{}'", value);
        }
        return std::nullopt;
    };
}

Check<std::string> not_empty() {
    return [](const std::string& value) -> std::optional<std::string> {
        if (value.empty()) {
            return std::string("must not be empty");
        }
        return std::nullopt;
    };
}

std::optional<MapReader> MapReader::open_file(const std::string& path, Issues& issues) {
    constexpr std::uintmax_t max_config_bytes = 16 << 20;
    if (auto size = input_file_size(path, max_config_bytes); !size) {
        issues.add({path, 0, 0, "", size.error().message});
        return std::nullopt;
    }
    YAML::Node root;
    try {
        root = YAML::LoadFile(path);
    } catch (const YAML::BadFile&) {
        issues.add({path, 0, 0, "", "cannot read the file (missing or not readable)"});
        return std::nullopt;
    } catch (const YAML::ParserException& error) {
        issues.add({path, error.mark.line + 1, error.mark.column + 1, "", "YAML syntax error: " + error.msg});
        return std::nullopt;
    }
    if (root.IsNull()) {
        // An empty file is a valid "all defaults" configuration.
        root = YAML::Node(YAML::NodeType::Map);
    }
    return MapReader(root, std::make_shared<const std::string>(path), issues, "");
}

MapReader MapReader::from_node(YAML::Node node, std::string file, Issues& issues, std::string path) {
    return MapReader(std::move(node), std::make_shared<const std::string>(std::move(file)), issues, std::move(path));
}

MapReader::MapReader(YAML::Node node, std::shared_ptr<const std::string> file, Issues& issues, std::string path)
    : node_(std::move(node)), file_(std::move(file)), issues_(&issues), path_(std::move(path)) {
    if (!node_.IsMap()) {
        report_at(node_, path_.empty() ? "(document)" : path_,
                  "must be a mapping of keys to values, got " + describe(node_));
        node_ = YAML::Node(YAML::NodeType::Map);
    }
}

YAML::Node MapReader::lookup(std::string_view key) const {
    // Through a const node: a lookup must never insert the key.
    const YAML::Node& node = node_;
    return node[std::string(key)];
}

std::string MapReader::key_path(std::string_view key) const {
    return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
}

void MapReader::report_at(const YAML::Node& node, const std::string& key, std::string message) {
    const YAML::Mark mark = node.Mark();
    const bool has_mark = !mark.is_null();
    issues_->add({*file_, has_mark ? mark.line + 1 : 0, has_mark ? mark.column + 1 : 0, key, std::move(message)});
}

void MapReader::report(std::string_view key, std::string message) {
    known_keys_.emplace(key);  // one issue per key: not also "unknown key" at finish()
    const YAML::Node child = lookup(key);
    report_at(child.IsDefined() ? child : node_, key_path(key), std::move(message));
}

bool MapReader::has(std::string_view key) const {
    const YAML::Node child = lookup(key);
    return child.IsDefined();
}

template <class T>
std::optional<T> MapReader::decode(std::string_view key, const Check<T>& check) {
    known_keys_.emplace(key);
    const YAML::Node child = lookup(key);
    T value{};
    if (!child.IsScalar() || !YAML::convert<T>::decode(child, value)) {
        report_at(child, key_path(key), fmt::format("expected {}, got {}", type_name<T>(), describe(child)));
        return std::nullopt;
    }
    if (check) {
        if (auto problem = check(value)) {
            report_at(child, key_path(key), *problem);
            return std::nullopt;
        }
    }
    return value;
}

template std::optional<int> MapReader::decode<int>(std::string_view, const Check<int>&);
template std::optional<std::int64_t> MapReader::decode<std::int64_t>(std::string_view, const Check<std::int64_t>&);
template std::optional<double> MapReader::decode<double>(std::string_view, const Check<double>&);
template std::optional<bool> MapReader::decode<bool>(std::string_view, const Check<bool>&);
template std::optional<std::string> MapReader::decode<std::string>(std::string_view, const Check<std::string>&);

std::vector<std::string> MapReader::string_list(std::string_view key, std::vector<std::string> fallback,
                                                const Check<std::string>& check) {
    known_keys_.emplace(key);
    const YAML::Node child = lookup(key);
    if (!child.IsDefined()) {
        return fallback;
    }
    if (!child.IsSequence()) {
        report_at(child, key_path(key), "expected a list of strings, got " + describe(child));
        return fallback;
    }
    std::vector<std::string> values;
    for (std::size_t i = 0; i < child.size(); ++i) {
        const YAML::Node item = child[i];
        const std::string item_key = fmt::format("{}[{}]", key_path(key), i);
        if (!item.IsScalar()) {
            report_at(item, item_key, "expected a string, got " + describe(item));
            continue;
        }
        if (check) {
            if (auto problem = check(item.Scalar())) {
                report_at(item, item_key, *problem);
                continue;
            }
        }
        values.push_back(item.Scalar());
    }
    return values;
}

MapReader MapReader::map(std::string_view key) {
    known_keys_.emplace(key);
    const YAML::Node child = lookup(key);
    if (!child.IsDefined() || child.IsNull()) {
        return MapReader(YAML::Node(YAML::NodeType::Map), file_, *issues_, key_path(key));
    }
    return MapReader(child, file_, *issues_, key_path(key));
}

std::string MapReader::raw_map(std::string_view key) {
    known_keys_.emplace(key);
    const YAML::Node child = lookup(key);
    if (!child.IsDefined() || child.IsNull()) {
        return {};
    }
    if (!child.IsMap()) {
        report_at(child, key_path(key), "expected a mapping, got " + describe(child));
        return {};
    }
    return YAML::Dump(child);
}

std::vector<MapReader> MapReader::map_list(std::string_view key) {
    known_keys_.emplace(key);
    const YAML::Node child = lookup(key);
    std::vector<MapReader> items;
    if (!child.IsDefined() || child.IsNull()) {
        return items;
    }
    if (!child.IsSequence()) {
        report_at(child, key_path(key), "expected a list of mappings, got " + describe(child));
        return items;
    }
    for (std::size_t i = 0; i < child.size(); ++i) {
        items.push_back(MapReader(child[i], file_, *issues_, fmt::format("{}[{}]", key_path(key), i)));
    }
    return items;
}

void MapReader::finish() {
    for (const auto& entry : node_) {
        const std::string key = entry.first.Scalar();
        if (known_keys_.find(key) == known_keys_.end()) {
            report_at(entry.first, key_path(key), "unknown key (misspelt, or not valid here)");
        }
    }
}

}  // namespace armada::config
