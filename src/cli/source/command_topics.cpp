// armada topics: the topic catalogue with types and QoS profiles.

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <iostream>
#include <memory>

#include "armada/dds/topics.hpp"
#include "commands.hpp"

namespace armada::cli {

void add_topics_command(CLI::App& app, Run& run) {
    auto* command = app.add_subcommand("topics", "List every armada topic, its type and QoS profile");
    auto json = std::make_shared<bool>(false);
    command->add_flag("--json", *json, "Print the list as JSON");
    command->callback([&run, json] {
        run = [json] {
            const auto& topics = dds::topic_catalogue();
            if (*json) {
                nlohmann::json out = nlohmann::json::array();
                for (const auto& topic : topics) {
                    out.push_back({{"name", topic.name},
                                   {"type", topic.type_name},
                                   {"writer_profile", topic.profile + ".writer"},
                                   {"reader_profile", topic.profile + ".reader"},
                                   {"max_serialized_bytes", topic.max_serialized_bytes}});
                }
                std::cout << out.dump(2) << '\n';
                return exit_success;
            }
            std::cout << fmt::format("{:<30} {:<34} {:>12}\n", "TOPIC", "TYPE", "MAX BYTES");
            for (const auto& topic : topics) {
                std::cout << fmt::format("{:<30} {:<34} {:>12}\n", topic.name, topic.type_name,
                                         topic.max_serialized_bytes);
            }
            std::cout << "QoS: config/qos.xml profiles <topic>.writer / <topic>.reader; "
                         "see docs/topics.md\n";
            return exit_success;
        };
    });
}

}  // namespace armada::cli
