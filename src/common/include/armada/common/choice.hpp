#pragma once

// An enumeration's spelling in configuration files, CLI flags and JSON: one
// table per enumeration names every value, and everything that reads or
// writes the name goes through it.

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace armada {

template <class E>
struct Choice {
    std::string_view name;
    E value;
};

template <class E, std::size_t N>
constexpr std::string_view name_of(const std::array<Choice<E>, N>& choices, E value) {
    for (const auto& choice : choices) {
        if (choice.value == value) return choice.name;
    }
    return "unknown";
}

template <class E, std::size_t N>
constexpr std::optional<E> parse_choice(const std::array<Choice<E>, N>& choices, std::string_view name) {
    for (const auto& choice : choices) {
        if (choice.name == name) return choice.value;
    }
    return std::nullopt;
}

template <class E, std::size_t N>
std::vector<std::string> choice_names(const std::array<Choice<E>, N>& choices) {
    std::vector<std::string> names;
    for (const auto& choice : choices) names.emplace_back(choice.name);
    return names;
}

// "a, b or c", for messages that say what was expected.
template <class E, std::size_t N>
std::string choice_list(const std::array<Choice<E>, N>& choices) {
    std::string list;
    for (std::size_t i = 0; i < N; ++i) {
        if (i > 0) list += i + 1 == N ? " or " : ", ";
        list += choices[i].name;
    }
    return list;
}

}  // namespace armada
