#!/usr/bin/python3
"""Reads armada's exports with the readers training code uses (python3-zarr,
numcodecs, python3-h5py, numpy) and checks them against the expected values
the test wrote: check_export.py EXPECTED.json ZARR HDF5 [LIBRARY_DIR]."""
import json
import sys

import h5py
import numpy as np
import zarr


def check(condition, what):
    if not condition:
        print("MISMATCH:", what, file=sys.stderr)
        sys.exit(1)


def colours(images):
    return [[int(round(c)) for c in image.reshape(-1, 3).mean(axis=0)] for image in images]


def close_colours(got, want, what):
    for row, (g, w) in enumerate(zip(got, want)):
        check(all(abs(a - b) <= 3 for a, b in zip(g, w)), f"{what} row {row}: colour {g}, expected {w}")
    check(len(got) == len(want), f"{what}: {len(got)} rows, expected {len(want)}")


def main():
    expected = json.load(open(sys.argv[1]))
    rows = expected["rows"]

    z = zarr.open(sys.argv[2], mode="r")
    check(list(z["meta/episode_ends"][:]) == expected["episode_ends"], f"episode_ends {z['meta/episode_ends'][:]}")
    check(z["data/side_cam"].shape == (rows, 24, 32, 3), f"side_cam shape {z['data/side_cam'].shape}")
    check(z["data/side_cam"].dtype == np.uint8, "side_cam dtype")
    check(z["data/action"].shape == (rows, 10), f"action shape {z['data/action'].shape}")
    check(np.allclose(z["data/action"][:, 0], expected["action_x"]), f"action x {z['data/action'][:, 0]}")
    check(np.allclose(z["data/action"][:, 9], expected["gripper_command"]), f"gripper command {z['data/action'][:, 9]}")
    check(np.allclose(z["data/tcp_pose"][:, 0], expected["tcp_x"]), f"tcp x {z['data/tcp_pose'][:, 0]}")
    check(list(z["data/action_mode"][:]) == expected["action_mode"], f"action_mode {z['data/action_mode'][:]}")
    check(list(z["data/step"][:]) == expected["steps"], f"step {z['data/step'][:]}")
    close_colours(colours(z["data/side_cam"][:]), expected["side_rgb"], "zarr side_cam")
    tags = z["meta"].attrs["episodes"][0]
    for key, value in expected["tags"].items():
        check(tags[key] == value, f"zarr tag {key}: {tags[key]!r}, expected {value!r}")
    if expected.get("sample_weights"):
        w = z["data/sample_weight"][:]
        check(np.allclose(w, expected["sample_weights"], atol=1e-6), f"sample weights {w}")

    f = h5py.File(sys.argv[3], "r")
    check(f["data"].attrs["total"] == rows, "total")
    demo = f["data/demo_0"]
    check(demo.attrs["num_samples"] == rows, "num_samples")
    check(demo["obs/side_cam"].shape == (rows, 24, 32, 3), "hdf5 side_cam shape")
    check(np.allclose(demo["actions"][:, 0], expected["action_x"]), "hdf5 actions")
    check(list(demo["action_modes"][:]) == expected["hdf5_action_modes"], f"action_modes {demo['action_modes'][:]}")
    check(list(demo["intv_labels"][:]) == expected["intv_labels"], f"intv_labels {demo['intv_labels'][:]}")
    check(list(demo["dones"][:]) == [0] * (rows - 1) + [1], "dones")
    check(list(demo["rewards"][:]) == expected["rewards"], f"rewards {demo['rewards'][:]}")
    close_colours(colours(demo["obs/side_cam"][:]), expected["side_rgb"], "hdf5 side_cam")
    for key, value in expected["tags"].items():
        got = demo.attrs[key]
        got = json.loads(got) if key == "operators" else got
        check(got == value, f"hdf5 tag {key}: {got!r}, expected {value!r}")

    if len(sys.argv) > 4:
        import glob
        files = sorted(glob.glob(sys.argv[4] + "/*.npy"))
        check(len(files) == 1, f"library files {files}")
        m = np.load(files[0])
        check(m.dtype == np.float32 and m.shape == (rows, 3), f"library matrix {m.dtype} {m.shape}")
        check(list(m[:, 0]) == expected["library_steps"], f"library steps {m[:, 0]}")
        check(list(m[:, 2]) == expected["library_segments"], f"library segments {m[:, 2]}")
    print("exports match")


main()
