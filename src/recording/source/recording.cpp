#include "armada/recording/recording.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <map>

#include "armada/dds/cdr.hpp"
#include "armada/dds/topics.hpp"
#include "armada/mcap/mcap.hpp"
#include "armada/messages/schemas.hpp"

namespace armada::recording {

namespace {

constexpr std::size_t max_warnings_per_file = 5;

using Sink = std::function<bool(const mcap::MessageView&)>;

template <class T>
void add_sink(std::map<std::string, Sink>& sinks, std::vector<Stamped<T>>& into) {
    sinks[std::string(dds::TopicTraits<T>::name)] = [&into](const mcap::MessageView& m) {
        Stamped<T> s;
        s.log_time = m.log_time;
        if (!dds::decode_cdr(m.data, m.size, s.msg)) {
            return false;
        }
        into.push_back(std::move(s));
        return true;
    };
}

template <class T>
void sort_by_log_time(std::vector<Stamped<T>>& v) {
    std::stable_sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.log_time < b.log_time; });
}

}  // namespace

Result<std::vector<std::string>> recording_files(const std::vector<std::string>& paths) {
    namespace fs = std::filesystem;
    std::vector<std::string> files;
    for (const auto& path : paths) {
        std::error_code ec;
        if (fs::is_directory(path, ec)) {
            std::vector<std::string> inside;
            for (const auto& entry : fs::directory_iterator(path, ec)) {
                if (entry.path().extension() == ".mcap") inside.push_back(entry.path().string());
            }
            if (inside.empty()) {
                return Error{fmt::format("{}: a folder without .mcap files", path)};
            }
            std::sort(inside.begin(), inside.end());
            files.insert(files.end(), inside.begin(), inside.end());
        } else if (fs::exists(path, ec)) {
            files.push_back(path);
        } else {
            return Error{fmt::format("{}: no such file or folder", path)};
        }
    }
    return files;
}

Result<Recording> load(const std::vector<std::string>& paths, const LoadOptions& options) {
    Recording r;
    std::map<std::string, Sink> sinks;
    if (options.observations) {
        add_sink(sinks, r.observations);
    }
    add_sink(sinks, r.embeddings);
    add_sink(sinks, r.indices);
    add_sink(sinks, r.alerts);
    add_sink(sinks, r.thresholds);
    add_sink(sinks, r.requests);
    add_sink(sinks, r.operators);
    add_sink(sinks, r.assignments);
    add_sink(sinks, r.events);
    std::map<std::string, std::string> type_names;
    for (const auto& topic : dds::topic_catalogue()) {
        type_names[topic.name] = topic.type_name;
    }
    bool any = false;
    for (const auto& path : paths) {
        // Streamed: a channel is known before its first message, so each
        // message is decoded as it is read and only one chunk is in memory.
        std::map<std::uint16_t, mcap::SchemaInfo> schemas;
        std::map<std::uint16_t, std::string> topics;
        std::map<std::uint16_t, const Sink*> by_channel;
        std::size_t file_warnings = 0;
        mcap::Visitor visitor;
        visitor.on_schema = [&](const mcap::SchemaInfo& schema) { schemas[schema.id] = schema; };
        visitor.on_channel = [&](const mcap::ChannelInfo& channel) {
            if (!topics.emplace(channel.id, channel.topic).second) {
                return;  // again, in the summary
            }
            const auto sink = sinks.find(channel.topic);
            if (sink == sinks.end()) {
                return;
            }
            const auto schema = schemas.find(channel.schema_id);
            const std::string schema_name = schema == schemas.end() ? "" : schema->second.name;
            if (channel.message_encoding != "cdr" || schema_name != type_names[channel.topic]) {
                r.warnings.push_back(fmt::format("{}: channel '{}' holds '{}' in '{}', not {} in cdr: skipped", path,
                                                 channel.topic, schema_name, channel.message_encoding,
                                                 type_names[channel.topic]));
                return;
            }
            if (schema->second.data != messages::schema_text(schema_name)) {
                // Final types: another IDL's layout does not decode here (docs/topics.md, "Compatibility").
                r.warnings.push_back(
                    fmt::format("{}: channel '{}' was recorded with another IDL of {} than this "
                                "build's: skipped (read it with the armada that recorded it)",
                                path, channel.topic, schema_name));
                return;
            }
            by_channel[channel.id] = &sink->second;
        };
        visitor.on_message = [&](const mcap::MessageView& m) {
            if (!any || m.log_time < r.start_time) r.start_time = m.log_time;
            r.end_time = std::max(r.end_time, m.log_time);
            any = true;
            const auto sink = by_channel.find(m.channel_id);
            if (sink == by_channel.end()) {
                return;
            }
            if (!(*sink->second)(m)) {
                ++r.undecodable;
                if (file_warnings++ < max_warnings_per_file) {
                    r.warnings.push_back(fmt::format("{}: message {} on '{}' (log time {}) does not decode: skipped",
                                                     path, m.sequence, topics[m.channel_id], m.log_time));
                }
            }
        };
        auto status = mcap::read_stream(path, visitor);
        if (!status) {
            return status.error();
        }
        r.files.push_back(path);
        if (options.progress) options.progress(r.files.size(), paths.size());
        if (!status->complete) {
            r.warnings.push_back(
                fmt::format("{}: {}; read its {} complete chunk(s)", path, status->truncation, status->chunks));
        }
    }
    sort_by_log_time(r.observations);
    sort_by_log_time(r.embeddings);
    sort_by_log_time(r.indices);
    sort_by_log_time(r.alerts);
    sort_by_log_time(r.thresholds);
    sort_by_log_time(r.requests);
    sort_by_log_time(r.operators);
    sort_by_log_time(r.assignments);
    sort_by_log_time(r.events);
    return r;
}

}  // namespace armada::recording
