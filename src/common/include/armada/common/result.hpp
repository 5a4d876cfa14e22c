#pragma once

// An expected-style result for library boundaries: a value or an Error that
// says what failed and why. Libraries return these; only executables throw.

#include <string>
#include <utility>
#include <variant>

namespace armada {

// What an executable does about an error: a usage or configuration error
// (the caller can fix the arguments or the file) exits 2, a runtime failure 1.
enum class ErrorKind { runtime, usage, config };

struct Error {
    std::string message;
    ErrorKind kind = ErrorKind::runtime;
};

inline Error usage_error(std::string message) {
    return {std::move(message), ErrorKind::usage};
}
inline Error config_error(std::string message) {
    return {std::move(message), ErrorKind::config};
}

template <class T>
class [[nodiscard]] Result {
public:
    Result(T value) : state_(std::move(value)) {}      // NOLINT: implicit by design
    Result(Error error) : state_(std::move(error)) {}  // NOLINT

    bool ok() const { return std::holds_alternative<T>(state_); }
    explicit operator bool() const { return ok(); }

    T& value() & { return std::get<T>(state_); }
    const T& value() const& { return std::get<T>(state_); }
    T&& value() && { return std::get<T>(std::move(state_)); }
    T* operator->() { return &value(); }
    const T* operator->() const { return &value(); }
    T& operator*() & { return value(); }
    const T& operator*() const& { return value(); }

    const Error& error() const { return std::get<Error>(state_); }

private:
    std::variant<T, Error> state_;
};

template <>
class [[nodiscard]] Result<void> {
public:
    Result() = default;
    Result(Error error) : error_(std::move(error)), ok_(false) {}  // NOLINT

    bool ok() const { return ok_; }
    explicit operator bool() const { return ok_; }
    const Error& error() const { return error_; }

private:
    Error error_;
    bool ok_ = true;
};

inline Result<void> success() {
    return {};
}

}  // namespace armada
