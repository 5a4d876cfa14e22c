#!/usr/bin/env python3
"""A policy process for a robot node with `policy.kind: external` (docs/connect-your-robot.md).

For every new Observation of its robot it publishes the action to take (a
PolicyAction) and, from step 1 on, the step's embedding with sampled action
chunks (a PolicyEmbedding, FLOAT's and STAC's input). Two policies:

  --goal X Y Z        a proportional reach towards a point (no learning: the plumbing)
  --policy-file F.pt  the learned visuomotor policy of `armada policy train`, or a file
                      written following docs/policy.md, run with python3-torch

    python3 policy.py --robot-id robot_1 --goal 0.2 0.1 0.1
"""

import argparse
import signal
import sys

import numpy as np

import armada

EXECUTE_STEPS = 2  # of each chunk the learned policy predicts (Ta)
SAMPLES, HORIZON = 16, 8


class Reach:
    """Towards the goal at no more than max_step per step; closes the gripper once there."""

    def __init__(self, goal, max_step, rng):
        self.goal = np.asarray(goal, dtype=float)
        self.max_step = max_step
        self.rng = rng

    def act(self, observation):
        step = self.goal - np.asarray(observation.position)
        distance = float(np.linalg.norm(step))
        if distance > self.max_step:
            step *= self.max_step / distance
        return step, 1.0 if distance < 0.01 else 0.0

    def embed(self, observation, action):
        # An 8 x 8 grey thumbnail of the side camera: what a vision encoder's latent would stand for.
        side = observation.side
        if side is None:
            return None, None
        grey = side.mean(axis=2)
        h, w = grey.shape
        thumb = grey[: h - h % 8, : w - w % 8].reshape(8, h // 8, 8, w // 8).mean(axis=(1, 3)) / 255.0
        step, gripper = action
        chunk = np.tile(np.append(step, gripper), (SAMPLES, HORIZON, 1))
        samples = chunk + self.rng.normal(0.0, 0.002, chunk.shape)
        return thumb.astype(np.float32).ravel(), samples.astype(np.float32)


class Learned:
    """The TorchScript visuomotor policy: encode both cameras and the pose, act on the heaviest mode's chunk."""

    def __init__(self, path, rng):
        import torch  # python3-torch

        self.torch = torch
        self.model = torch.jit.load(path)
        self.model.eval()
        self.rng = rng
        self.queue = []  # ((segment, step) it is for, displacement, gripper)

    def _tensors(self, observation):
        torch = self.torch
        rgb = lambda image: torch.from_numpy(np.ascontiguousarray(image[:, :, ::-1]))[None]  # BGR -> RGB
        proprio = torch.tensor([list(observation.position) + list(observation.rot6d) + [observation.gripper]],
                               dtype=torch.float32)
        return rgb(observation.side), rgb(observation.wrist), proprio

    def act(self, observation):
        here = (observation.segment, observation.step)
        if not self.queue or self.queue[0][0] != here:
            with self.torch.no_grad():
                chunk = self.model.forward(*self._tensors(observation))[0].numpy()
            self.queue = [((observation.segment, observation.step + t), chunk[t, :3], float(chunk[t, 3]))
                          for t in range(min(EXECUTE_STEPS, len(chunk)))]
        _, step, gripper = self.queue.pop(0)
        return step, min(max(gripper, 0.0), 1.0)

    def embed(self, observation, action):
        with self.torch.no_grad():
            latent = self.model.encode(*self._tensors(observation))
            log_weights, means, spreads = self.model.decode(latent)
        weights = self.torch.softmax(log_weights[0], dim=0).numpy()
        modes = self.rng.choice(len(weights), size=SAMPLES, p=weights / weights.sum())
        means, spreads = means[0].numpy(), spreads[0].numpy()
        samples = means[modes] + spreads[modes] * self.rng.standard_normal(means[modes].shape)
        return latent[0].numpy().astype(np.float32), samples[:, :HORIZON].astype(np.float32)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robot-id", required=True)
    parser.add_argument("--domain-id", type=int, default=0)
    parser.add_argument("--profile", default="loopback", help="armada DDS profile (loopback, lan, or an XML file)")
    which = parser.add_mutually_exclusive_group(required=True)
    which.add_argument("--goal", type=float, nargs=3, metavar=("X", "Y", "Z"))
    which.add_argument("--policy-file")
    parser.add_argument("--max-step", type=float, default=0.02, help="reach: metres per step at most")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()

    stopping = []
    signal.signal(signal.SIGTERM, lambda *_: stopping.append(True))
    signal.signal(signal.SIGINT, lambda *_: stopping.append(True))

    rng = np.random.default_rng(args.seed)
    policy = Learned(args.policy_file, rng) if args.policy_file else Reach(args.goal, args.max_step, rng)
    participant = armada.Participant(args.domain_id, args.profile, "policy " + args.robot_id, args.robot_id)
    link = armada.PolicyLink(participant, args.robot_id)
    print(f"policy {args.robot_id}: up ({type(policy).__name__})", file=sys.stderr, flush=True)
    answered = 0
    while not stopping:
        observation = link.wait_observation(timeout_s=0.5)
        if observation is None:
            continue
        if observation.side is None or observation.wrist is None:
            # A frame that did not decode: hold still this step rather than guess.
            link.publish_action(observation, [0.0, 0.0, 0.0], observation.gripper)
            continue
        action = policy.act(observation)
        link.publish_action(observation, action[0].tolist(), action[1])
        if observation.step > 0:
            embedding, samples = policy.embed(observation, action)
            if embedding is not None:
                link.publish_embedding(observation, embedding, samples)
        answered += 1
    print(f"policy {args.robot_id}: answered {answered} observations", file=sys.stderr, flush=True)


if __name__ == "__main__":
    main()
