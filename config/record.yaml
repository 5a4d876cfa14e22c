# armada record: writes every armada topic to MCAP.
output_dir: recordings
topics: []                      # empty: every armada topic; else names like armada/observation
compression: zstd               # zstd | none
chunk_size_kb: 1024
rotate:
  size_mb: 0                    # 0: no rotation by size
  minutes: 0                    # 0: no rotation by time
dds:
  domain_id: 0
  profile: loopback
log:
  level: info
