#include "armada/config/record_config.hpp"

#include "schema.hpp"

namespace armada::config {

namespace {

RecordConfig read_record(MapReader& root) {
    RecordConfig c;
    c.common = read_common(root);
    c.output_dir = root.optional<std::string>("output_dir", c.output_dir, not_empty());
    c.topics = root.string_list("topics", {}, not_empty());
    c.compression = root.choice("compression", c.compression, compressions);
    // Far below the 1 GiB a reader takes per chunk.
    c.chunk_size_kb = root.optional("chunk_size_kb", c.chunk_size_kb, in_range(1, 65536));
    c.chunk_max_age_s = root.optional("chunk_max_age_s", c.chunk_max_age_s, in_range(0.05, 3600.0));
    c.foxglove_views = root.optional("foxglove_views", c.foxglove_views);
    MapReader rotate = root.map("rotate");
    c.rotate_size_mb = rotate.optional("size_mb", c.rotate_size_mb, in_range(0, 1048576));
    c.rotate_minutes = rotate.optional("minutes", c.rotate_minutes, in_range(0, 10080));
    rotate.finish();
    MapReader retention = root.map("retention");
    c.retention_max_total_mb = retention.optional("max_total_mb", c.retention_max_total_mb, in_range(0, 1 << 30));
    c.retention_min_free_mb = retention.optional("min_free_mb", c.retention_min_free_mb, in_range(0, 1 << 30));
    c.retention_max_age_days = retention.optional("max_age_days", c.retention_max_age_days, in_range(0, 36500));
    if (c.retention_max_total_mb > 0 && c.rotate_size_mb > 0 && c.retention_max_total_mb <= c.rotate_size_mb) {
        retention.report("max_total_mb", "must be larger than rotate.size_mb (the open file counts too), or 0");
    }
    retention.finish();
    return c;
}

}  // namespace

Result<RecordConfig> load_record_config(const std::string& path) {
    return load<RecordConfig>(path, read_record);
}

}  // namespace armada::config
