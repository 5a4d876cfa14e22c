#pragma once

// Validating access to a YAML document. Every problem is collected (not just
// the first) as "<file>:<line>:<column>: <key>: <message>", so one run of
// `armada config check` shows everything wrong with a file.

#include <yaml-cpp/yaml.h>

#include <array>
#include <functional>
#include <initializer_list>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "armada/common/choice.hpp"
#include "armada/common/result.hpp"

namespace armada::config {

struct Issue {
    std::string file;
    int line = 0;     // 1-based; 0 when the file could not be read at all
    int column = 0;   // 1-based
    std::string key;  // dotted path, e.g. "dds.domain_id" or "libraries[1].path"
    std::string message;

    std::string to_string() const;
};

class Issues {
public:
    void add(Issue issue) { issues_.push_back(std::move(issue)); }
    bool empty() const { return issues_.empty(); }
    const std::vector<Issue>& list() const { return issues_; }
    // All issues, one per line, for an Error.
    std::string to_string() const;

private:
    std::vector<Issue> issues_;
};

// A check on a decoded value: returns an error text, or nullopt when fine.
template <class T>
using Check = std::function<std::optional<std::string>(const T&)>;

Check<double> in_range(double low, double high);
Check<int> in_range(int low, int high);
Check<double> positive();
Check<std::string> one_of(std::initializer_list<std::string_view> choices);
Check<std::string> one_of(const std::vector<std::string_view>& choices);
// Ids travel in bounded DDS strings (ID_MAX = 64): letters, digits, '_', '-', '.'.
Check<std::string> identifier();
Check<std::string> not_empty();

// An enumeration's YAML spelling (armada/common/choice.hpp): configurations
// hold the enum, parsed at load, never the string.
using armada::Choice;
using armada::choice_names;
using armada::name_of;
using armada::parse_choice;

// A view on one YAML mapping at a key path. Reading a key marks it as known;
// finish() reports every key that nothing read (usually a typo).
class MapReader {
public:
    // Parses a file; syntax errors and unreadable files go to issues.
    static std::optional<MapReader> open_file(const std::string& path, Issues& issues);
    static MapReader from_node(YAML::Node node, std::string file, Issues& issues, std::string path = "");

    template <class T>
    T required(std::string_view key, const Check<T>& check = {});
    template <class T>
    T optional(std::string_view key, T fallback, const Check<T>& check = {});
    // One of `choices` by name; anything else is an issue naming them all.
    template <class E, std::size_t N>
    E choice(std::string_view key, E fallback, const std::array<Choice<E>, N>& choices);
    std::vector<std::string> string_list(std::string_view key, std::vector<std::string> fallback,
                                         const Check<std::string>& check = {});
    // A nested mapping; a missing key gives an empty mapping (all defaults).
    MapReader map(std::string_view key);
    // A mapping left unchecked, as YAML text, for its consumer to read (a
    // plugin's own settings); empty when missing.
    std::string raw_map(std::string_view key);
    // A sequence of mappings, e.g. "libraries".
    std::vector<MapReader> map_list(std::string_view key);
    bool has(std::string_view key) const;

    // Reports an issue at this mapping (for checks that span several keys).
    void report(std::string_view key, std::string message);
    void finish();

    const std::string& file() const { return *file_; }

private:
    MapReader(YAML::Node node, std::shared_ptr<const std::string> file, Issues& issues, std::string path);

    YAML::Node lookup(std::string_view key) const;
    std::string key_path(std::string_view key) const;
    void report_at(const YAML::Node& node, const std::string& key, std::string message);
    template <class T>
    std::optional<T> decode(std::string_view key, const Check<T>& check);

    YAML::Node node_;
    std::shared_ptr<const std::string> file_;
    Issues* issues_;
    std::string path_;
    std::set<std::string, std::less<>> known_keys_;
};

template <class T>
T MapReader::required(std::string_view key, const Check<T>& check) {
    if (!has(key)) {
        known_keys_.emplace(key);
        report_at(node_, key_path(key), "required key is missing");
        return T{};
    }
    return decode<T>(key, check).value_or(T{});
}

template <class T>
T MapReader::optional(std::string_view key, T fallback, const Check<T>& check) {
    if (!has(key)) {
        known_keys_.emplace(key);
        return fallback;
    }
    return decode<T>(key, check).value_or(fallback);
}

template <class E, std::size_t N>
E MapReader::choice(std::string_view key, E fallback, const std::array<Choice<E>, N>& choices) {
    std::vector<std::string_view> names;
    for (const auto& c : choices) names.push_back(c.name);
    const std::string name = optional<std::string>(key, std::string(name_of(choices, fallback)), one_of(names));
    return parse_choice(choices, name).value_or(fallback);  // anything else was reported by one_of
}

}  // namespace armada::config
