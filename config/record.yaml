# armada record: writes every armada topic to MCAP.
output_dir: recordings
topics: []                      # empty: every armada topic; else names like armada/observation
compression: zstd               # zstd | none
chunk_size_kb: 1024
chunk_max_age_s: 1.0            # a chunk not full is written (and synced) after this long: what a crash can lose
foxglove_views: true            # camera frames and end-effector poses also as foxglove.CompressedImage and
                                # foxglove.PoseInFrame, channels armada/<robot>/{side_cam,wrist_cam,ee_pose}
rotate:                         # a new file when either is reached; 0 turns one off
  size_mb: 1024
  minutes: 60
retention:                      # closed recordings here, oldest first, removed while a limit is passed; 0: off
  max_total_mb: 102400          # all recordings together
  min_free_mb: 0                # free space left on the filesystem (it counts other programs' files too)
  max_age_days: 0
dds:
  domain_id: 0
  profile: loopback
log:
  level: info
