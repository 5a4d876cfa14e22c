#pragma once

// The MCAP record layout the writer and the reader share (internal).

#include <zlib.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

#include "armada/mcap/mcap.hpp"

namespace armada::mcap::detail {

constexpr char magic[] = {'\x89', 'M', 'C', 'A', 'P', '0', '\r', '\n'};
constexpr std::size_t magic_size = sizeof(magic);

enum Opcode : std::uint8_t {
    op_header = 0x01,
    op_footer = 0x02,
    op_schema = 0x03,
    op_channel = 0x04,
    op_message = 0x05,
    op_chunk = 0x06,
    op_message_index = 0x07,
    op_chunk_index = 0x08,
    op_statistics = 0x0B,
    op_summary_offset = 0x0E,
    op_data_end = 0x0F,
};

inline std::uint32_t crc32_of(std::string_view bytes, std::uint32_t crc = 0) {
    return static_cast<std::uint32_t>(
        ::crc32(crc, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size())));
}

// Little-endian serialisation of the spec's primitive types.
struct Out {
    std::string bytes;
    template <class T>
    void integer(T value) {
        for (std::size_t i = 0; i < sizeof(T); ++i) {
            bytes.push_back(static_cast<char>((static_cast<std::uint64_t>(value) >> (8 * i)) & 0xff));
        }
    }
    void string(const std::string& s) {
        integer<std::uint32_t>(static_cast<std::uint32_t>(s.size()));
        bytes += s;
    }
    void string_map(const std::map<std::string, std::string>& m) {
        Out entries;
        for (const auto& [k, v] : m) {
            entries.string(k);
            entries.string(v);
        }
        integer<std::uint32_t>(static_cast<std::uint32_t>(entries.bytes.size()));
        bytes += entries.bytes;
    }
    void offset_map(const std::map<std::uint16_t, std::uint64_t>& m) {
        integer<std::uint32_t>(static_cast<std::uint32_t>(m.size() * 10));
        for (const auto& [k, v] : m) {
            integer(k);
            integer(v);
        }
    }
};

inline std::string record(Opcode opcode, const std::string& content) {
    Out out;
    out.integer<std::uint8_t>(opcode);
    out.integer<std::uint64_t>(content.size());
    return out.bytes + content;
}

// Reading: a cursor that refuses to run past its end.
struct In {
    const std::uint8_t* data;
    std::size_t size;
    std::size_t at = 0;
    bool failed = false;

    bool need(std::size_t n) {
        if (size - at < n) {
            failed = true;
        }
        return !failed;
    }
    template <class T>
    T integer() {
        if (!need(sizeof(T))) return T{};
        std::uint64_t v = 0;
        for (std::size_t i = 0; i < sizeof(T); ++i) {
            v |= static_cast<std::uint64_t>(data[at + i]) << (8 * i);
        }
        at += sizeof(T);
        return static_cast<T>(v);
    }
    std::string string() {
        const auto n = integer<std::uint32_t>();
        if (!need(n)) return {};
        std::string s(reinterpret_cast<const char*>(data + at), n);
        at += n;
        return s;
    }
    std::map<std::string, std::string> string_map() {
        const auto n = integer<std::uint32_t>();
        const std::size_t end = at + n;
        std::map<std::string, std::string> m;
        if (!need(n)) return m;
        while (at < end && !failed) {
            auto k = string();
            m[k] = string();
        }
        return m;
    }
    std::map<std::uint16_t, std::uint64_t> offset_map() {
        const auto n = integer<std::uint32_t>();
        std::map<std::uint16_t, std::uint64_t> m;
        if (!need(n)) return m;
        const std::size_t end = at + n;
        while (at < end && !failed) {
            const auto k = integer<std::uint16_t>();
            m[k] = integer<std::uint64_t>();
        }
        return m;
    }
};

}  // namespace armada::mcap::detail
