#!/usr/bin/env python3
"""World positions of BVH joints and End Sites, computed here without the library, against what
mocap-test-bvh-world prints from the library's reader, Skeleton and pose jobs (to 1e-9).

This FK is the plain reading of BVH: a joint's local translation is its OFFSET, with each
position channel replacing the OFFSET component it names; its local rotation is the product of
its rotation channels in file order, first channel outermost (`Zrotation Xrotation Yrotation`
is Rz * Rx * Ry); world = parent_world * T(local translation) * R(local rotation). An End Site
is at its joint's world transform applied to its OFFSET.

Run: bvh_reference_fk.py --dump build/bin/mocap-test-bvh-world [--data ../shared/data]
                         [--group synthetic|shared_data]
The synthetic group writes its own BVH files into a temporary directory; the shared_data group
reads bvh/cmu_131_01.bvh and exits 77 (skipped) when it is absent.
"""

import argparse
import json
import math
import os
import random
import subprocess
import sys
import tempfile

TOLERANCE = 1e-9
SKIP = 77


# ---- a BVH parser of its own --------------------------------------------------------------


class Joint:
    def __init__(self, name, parent):
        self.name = name
        self.parent = parent
        self.offset = [0.0, 0.0, 0.0]
        self.channels = []
        self.end_site = None


def parse_bvh(text):
    """Returns (joints in file order, frames as lists of floats)."""
    lines = text.replace("\r", "").split("\n")
    joints = []
    stack = []  # joint index, or None for an End Site block
    row = 0
    while row < len(lines):
        words = lines[row].split()
        row += 1
        if not words:
            continue
        keyword = words[0].upper()
        if keyword == "HIERARCHY" or keyword == "{":
            continue
        if keyword in ("ROOT", "JOINT"):
            name = lines[row - 1].strip()[len(words[0]):].strip()
            parent = stack[-1] if stack else -1
            joints.append(Joint(name, parent))
            stack.append(len(joints) - 1)
        elif keyword == "END":
            stack.append(None)
        elif keyword == "OFFSET":
            offset = [float(w) for w in words[1:4]]
            if stack[-1] is None:
                joints[stack[-2]].end_site = offset
            else:
                joints[stack[-1]].offset = offset
        elif keyword == "CHANNELS":
            joints[stack[-1]].channels = [w.lower() for w in words[2:2 + int(words[1])]]
        elif keyword == "}":
            stack.pop()
        elif keyword == "MOTION":
            break
        else:
            raise ValueError("unexpected line %d: %r" % (row, lines[row - 1]))
    frames = []
    for line in lines[row:]:
        words = line.split()
        if not words or words[0].lower().startswith("frame"):
            continue
        frames.append([float(w) for w in words])
    return joints, frames


# ---- 3x4 transforms as nested lists -------------------------------------------------------


def rotation(axis, degrees):
    c = math.cos(math.radians(degrees))
    s = math.sin(math.radians(degrees))
    if axis == "x":
        return [[1, 0, 0], [0, c, -s], [0, s, c]]
    if axis == "y":
        return [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    return [[c, -s, 0], [s, c, 0], [0, 0, 1]]


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def apply(rot, vec):
    return [sum(rot[i][k] * vec[k] for k in range(3)) for i in range(3)]


def world_positions(joints, frame):
    """(joint positions, End Site positions in joint order) of one frame."""
    world = []  # (rotation, origin) per joint
    end_sites = []
    value = 0
    for joint in joints:
        translation = list(joint.offset)
        rot = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
        for channel in joint.channels:
            v = frame[value]
            value += 1
            axis = channel[0]
            if channel.endswith("position"):
                translation["xyz".index(axis)] = v
            else:
                rot = matmul(rot, rotation(axis, v))  # later channels are inner factors
        if joint.parent < 0:
            parent_rot = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
            parent_origin = [0.0, 0.0, 0.0]
        else:
            parent_rot, parent_origin = world[joint.parent]
        moved = apply(parent_rot, translation)
        origin = [parent_origin[i] + moved[i] for i in range(3)]
        joint_rot = matmul(parent_rot, rot)
        world.append((joint_rot, origin))
        if joint.end_site is not None:
            tip = apply(joint_rot, joint.end_site)
            end_sites.append([origin[i] + tip[i] for i in range(3)])
    return [origin for _, origin in world], end_sites


# ---- the check ----------------------------------------------------------------------------


def check_file(dump, path):
    with open(path, "r", encoding="utf-8", newline="") as handle:
        joints, frames = parse_bvh(handle.read())
    result = subprocess.run([dump, path], capture_output=True, text=True, check=False)
    if result.returncode != 0:
        print("FAIL %s: %s exited %d: %s" % (path, dump, result.returncode, result.stderr))
        return False
    library = json.loads(result.stdout)
    names = [joint.name for joint in joints]
    site_names = [joint.name for joint in joints if joint.end_site is not None]
    if library["joints"] != names or library["end_sites"] != site_names:
        print("FAIL %s: joints %r / end sites %r, expected %r / %r"
              % (path, library["joints"], library["end_sites"], names, site_names))
        return False
    if len(library["frames"]) != len(frames):
        print("FAIL %s: %d frames, expected %d" % (path, len(library["frames"]), len(frames)))
        return False
    worst = 0.0
    for f, frame in enumerate(frames):
        expected_joints, expected_sites = world_positions(joints, frame)
        got = library["frames"][f]
        pairs = [("joint", names[j], got["joints"][j], expected_joints[j])
                 for j in range(len(names))]
        pairs += [("End Site of", site_names[s], got["end_sites"][s], expected_sites[s])
                  for s in range(len(site_names))]
        for what, name, actual, expected in pairs:
            error = max(abs(actual[i] - expected[i]) for i in range(3))
            worst = max(worst, error)
            if not error <= TOLERANCE:
                print("FAIL %s: %s %r at frame %d (0-based): library %r, reference %r "
                      "(difference %.3g > %g)" % (path, what, name, f, actual, expected, error,
                                                  TOLERANCE))
                return False
    print("ok %s: %d joints, %d End Sites, %d frames, largest difference %.3g"
          % (path, len(names), len(site_names), len(frames), worst))
    return True


def random_frames(joints, count, seed):
    rng = random.Random(seed)
    frames = []
    for _ in range(count):
        values = []
        for joint in joints:
            for channel in joint.channels:
                values.append(rng.uniform(-170, 170) if channel.endswith("rotation")
                              else rng.uniform(-40, 40))
        frames.append(" ".join("%.6f" % v for v in values))
    return frames


def write_shape(directory, name, hierarchy, frame_count, frame_time, newline, seed):
    """Writes HIERARCHY text plus random frames; returns the path."""
    joints, _ = parse_bvh(hierarchy + "\nMOTION\n")
    frames = random_frames(joints, frame_count, seed)
    text = hierarchy.strip("\n") + "\nMOTION\nFrames: %d\nFrame Time: %s\n" % (
        frame_count, frame_time) + "\n".join(frames) + "\n"
    path = os.path.join(directory, name)
    with open(path, "w", encoding="utf-8", newline="") as handle:
        handle.write(text.replace("\n", newline))
    return path


# Six channels on every joint in Z X Y order, centimetre offsets, tabs, branching at the root
# and at the chest (link bones), End Sites, a zero offset.
SIX_CHANNELS = """HIERARCHY
ROOT Hips
{
\tOFFSET 0.0 91.5 0.0
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\tJOINT Spine
\t{
\t\tOFFSET 0.0 10.2 -1.5
\t\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\t\tJOINT Chest
\t\t{
\t\t\tOFFSET 0.0 20.0 0.5
\t\t\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\t\t\tJOINT Neck
\t\t\t{
\t\t\t\tOFFSET 0.0 25.0 0.0
\t\t\t\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\t\t\t\tEnd Site
\t\t\t\t{
\t\t\t\t\tOFFSET 0.0 12.0 3.0
\t\t\t\t}
\t\t\t}
\t\t\tJOINT Left Arm
\t\t\t{
\t\t\t\tOFFSET 18.0 20.0 0.0
\t\t\t\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\t\t\t\tEnd Site
\t\t\t\t{
\t\t\t\t\tOFFSET 28.0 0.0 0.0
\t\t\t\t}
\t\t\t}
\t\t\tJOINT Right Arm
\t\t\t{
\t\t\t\tOFFSET 0 0 0
\t\t\t\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\t\t\t\tEnd Site
\t\t\t\t{
\t\t\t\t\tOFFSET -28.0 0.0 0.0
\t\t\t\t}
\t\t\t}
\t\t}
\t}
\tJOINT LeftUpLeg
\t{
\t\tOFFSET 9.0 -5.0 0.0
\t\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0.0 -45.0 0.0
\t\t}
\t}
}
"""

# Every rotation order, channel counts 0 to 6 and mixed position/rotation channels, a root
# with two rotation channels and an End Site, names with punctuation, a joint with no child.
MIXED_CHANNELS = """HIERARCHY
ROOT pelvis (root)
{
  OFFSET 1 2 3
  CHANNELS 5 Yrotation Xposition Zposition Xrotation Yposition
  End Site
  {
    OFFSET 0 -1 0
  }
  JOINT a.b-c_1
  {
    OFFSET 0 4 0
    CHANNELS 3 Xrotation Yrotation Zrotation
    JOINT no channels
    {
      OFFSET 1 1 0
      CHANNELS 0
      JOINT two
      {
        OFFSET 0 2 1
        CHANNELS 2 Zrotation Xposition
        JOINT leaf, no child
        {
          OFFSET 0.5 0 0
          CHANNELS 1 Yrotation
        }
      }
    }
  }
  JOINT yzx
  {
    OFFSET -2 0 0
    CHANNELS 3 Yrotation Zrotation Xrotation
    JOINT zyx+pos
    {
      OFFSET -3 0 0
      CHANNELS 4 Zrotation Yposition Yrotation Xrotation
      End Site
      {
        OFFSET -1 0 0
      }
    }
    JOINT xzy
    {
      OFFSET 0 -3 0
      CHANNELS 3 Xrotation Zrotation Yrotation
      End Site
      {
        OFFSET 0 0 -1
      }
    }
  }
}
"""

# A single joint with one frame (and a root End Site: a link bone).
SINGLE_JOINT = """HIERARCHY
ROOT only
{
  OFFSET 0 0 0
  CHANNELS 3 Xrotation Zrotation Yrotation
  End Site
  {
    OFFSET 0 5 0
  }
}
"""


def run_synthetic(dump):
    with tempfile.TemporaryDirectory() as directory:
        paths = [
            write_shape(directory, "six_channels.bvh", SIX_CHANNELS, 40, "0.0333333", "\r\n", 1),
            write_shape(directory, "mixed channels.bvh", MIXED_CHANNELS, 40, "0.01", "\n", 2),
            write_shape(directory, "single.bvh", SINGLE_JOINT, 1, "1", "\n", 3),
        ]
        results = [check_file(dump, path) for path in paths]
    return all(results)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dump", required=True, help="the mocap-test-bvh-world program")
    parser.add_argument("--data", default=os.path.join("..", "shared", "data"))
    parser.add_argument("--group", choices=["synthetic", "shared_data"], default="synthetic")
    args = parser.parse_args()
    if args.group == "synthetic":
        return 0 if run_synthetic(args.dump) else 1
    path = os.path.join(args.data, "bvh", "cmu_131_01.bvh")
    if not os.path.isfile(path):
        print("SKIP: %s not found (shared test data absent)" % path)
        return SKIP
    return 0 if check_file(args.dump, path) else 1


if __name__ == "__main__":
    sys.exit(main())
