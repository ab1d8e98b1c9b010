#!/usr/bin/env python3
"""Contract tests of `mocap urdf` (docs/urdf.md).

Run: test_urdf_cli.py --mocap build/bin/mocap [--data ../shared/data] [--group synthetic|shared_data]
The URDF must pass Debian's check_urdf (liburdfdom-tools), and its joint chain, evaluated here by
an independent reader (xml.etree and plain Python matrices, none of mocapd's FK) at the
JointState positions of AMC frames, with the root's pose from the ASF root and the frame's root
values as TF would give it, must put every bone tip where `mocap fk --json` does, within 1e-9 m.
The shared_data group does the same on CMU 09 and exits 77 (CTest: skipped) without the data.
"""

import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

from cli_support import CliTestCase, have_data, main, mocap_file, run

TOLERANCE_M = 1e-9
METRES_PER_INCH = 0.0254


# --- plain 3x3 rotations and rigid transforms (R, t) ---------------------------------------------

def mat_mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def mat_vec(a, v):
    return [sum(a[i][k] * v[k] for k in range(3)) for i in range(3)]


def rotation_about(axis, angle):
    """Rotation by `angle` radians about the unit vector `axis` (Rodrigues)."""
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    t = 1.0 - c
    return [[c + x * x * t, x * y * t - z * s, x * z * t + y * s],
            [y * x * t + z * s, c + y * y * t, y * z * t - x * s],
            [z * x * t - y * s, z * y * t + x * s, c + z * z * t]]


UNIT = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


def rpy_matrix(roll, pitch, yaw):
    """URDF: fixed-axis roll about x, then pitch about y, then yaw about z."""
    return mat_mul(rotation_about(UNIT["Z"], yaw),
                   mat_mul(rotation_about(UNIT["Y"], pitch), rotation_about(UNIT["X"], roll)))


def compose(a, b):
    """Transform a then b as nested frames: a * b."""
    return (mat_mul(a[0], b[0]), [a[1][i] + v for i, v in enumerate(mat_vec(a[0], b[1]))])


IDENTITY = ([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [0.0, 0.0, 0.0])


# --- minimal ASF / AMC readers (only what the root pose and the JointState positions need) -------

def read_asf(path):
    """{"length", "angle", "root": {...}, "bones": {name: {"dofs", "limits"}}} of an ASF file."""
    asf = {"length": 1.0, "angle": "deg", "root": {}, "bones": {}}
    section, bone, in_limits = None, None, False
    with open(path) as f:
        for raw in f:
            line = raw.split("#", 1)[0].strip()
            if not line:
                continue
            if line.startswith(":"):
                section = line.split()[0]
                continue
            words = line.split()
            if section == ":units" and words[0] in ("length", "angle"):
                asf[words[0]] = float(words[1]) if words[0] == "length" else words[1]
            elif section == ":root":
                asf["root"][words[0]] = words[1:]
            elif section == ":bonedata":
                if words[0] == "begin":
                    bone, in_limits = {"dofs": [], "limits": []}, False
                elif words[0] == "end":
                    asf["bones"][bone["name"]] = bone
                elif words[0] == "name":
                    bone["name"] = words[1]
                elif words[0] == "dof":
                    bone["dofs"], in_limits = [w.lower() for w in words[1:]], False
                elif words[0] == "limits" or in_limits:
                    in_limits = True
                    pair = line.split("limits", 1)[-1].strip().strip("()").split()
                    bone["limits"].append(tuple(float(v) for v in pair))
                else:
                    in_limits = False
    return asf


def read_amc(path):
    """(angle unit, [ {bone: [values]} per frame ]) of an AMC file."""
    unit, frames = "deg", []
    with open(path) as f:
        for raw in f:
            line = raw.strip()
            if not line or line.startswith("#"):
                continue
            if line.startswith(":"):
                if line.upper() == ":RADIANS":
                    unit = "rad"
                continue
            words = line.split()
            if len(words) == 1 and words[0].isdigit():
                frames.append({})
            else:
                frames[-1][words[0]] = [float(v) for v in words[1:]]
    return unit, frames


def radians(value, unit):
    return math.radians(value) if unit.startswith("deg") else value


def joint_state(asf, amc_unit, frame, scale):
    """{"<bone>_<dof>": position}: rotations in radians, translations in URDF length units."""
    positions = {}
    for name, bone in asf["bones"].items():
        seen = {}
        for dof, value in zip(bone["dofs"], frame.get(name, [0.0] * len(bone["dofs"]))):
            if dof == "l":
                continue
            seen[dof] = seen.get(dof, 0) + 1
            key = f"{name}_{dof}" + (f"_{seen[dof]}" if seen[dof] > 1 else "")
            positions[key] = radians(value, amc_unit) if dof.startswith("r") else value * scale
    return positions


def root_pose(asf, amc_unit, frame, scale):
    """The world -> root transform TF carries: position + (tx, ty, tz), then the orientation line
    and the rx ry rz values, each composed in the root's axis order (application order)."""
    root = asf["root"]
    order = root.get("axis", ["XYZ"])[0].upper()
    values = dict(zip((w.lower() for w in root["order"]), frame["root"]))

    def rotation(angles):  # angles: {"X": radians, ...}
        m = IDENTITY[0]
        for axis in order:
            m = mat_mul(rotation_about(UNIT[axis], angles[axis]), m)
        return m

    orientation = [radians(float(v), asf["angle"]) for v in root.get("orientation", [0, 0, 0])]
    dofs = {axis: radians(values.get("r" + axis.lower(), 0.0), amc_unit) for axis in "XYZ"}
    position = [float(v) for v in root.get("position", [0, 0, 0])]
    origin = [(p + values.get("t" + a, 0.0)) * scale for p, a in zip(position, "xyz")]
    return (mat_mul(rotation(dict(zip("XYZ", orientation))), rotation(dofs)), origin)


# --- the independent URDF reader --------------------------------------------------------------

def floats(text, default="0 0 0"):
    return [float(v) for v in (text or default).split()]


def read_urdf(text):
    """(root link, {link: [(joint dict), ...] of the joints it is parent of}, joints by name)."""
    robot = ET.fromstring(text)
    links = [link.get("name") for link in robot.findall("link")]
    joints, children, child_links = {}, {}, set()
    for element in robot.findall("joint"):
        origin = element.find("origin")
        axis = element.find("axis")
        limit = element.find("limit")
        joint = {
            "name": element.get("name"), "type": element.get("type"),
            "parent": element.find("parent").get("link"),
            "child": element.find("child").get("link"),
            "xyz": floats(origin.get("xyz") if origin is not None else None),
            "rpy": floats(origin.get("rpy") if origin is not None else None),
            "axis": floats(axis.get("xyz") if axis is not None else None, "1 0 0"),
            "limit": None if limit is None else (float(limit.get("lower", 0)),
                                                 float(limit.get("upper", 0))),
        }
        joints[joint["name"]] = joint
        children.setdefault(joint["parent"], []).append(joint)
        child_links.add(joint["child"])
    roots = [link for link in links if link not in child_links]
    assert len(roots) == 1, f"URDF has {len(roots)} root links: {roots}"
    return roots[0], children, joints, links


def link_poses(urdf, root_transform, positions):
    """World transform of every link: the joints' origins and motions from the root down."""
    root, children, _, _ = urdf
    poses, stack = {root: root_transform}, [root]
    while stack:
        link = stack.pop()
        for joint in children.get(link, []):
            local = (rpy_matrix(*joint["rpy"]), joint["xyz"])
            q = positions.get(joint["name"], 0.0) if joint["type"] != "fixed" else 0.0
            n = math.sqrt(sum(a * a for a in joint["axis"]))
            axis = [a / n for a in joint["axis"]]
            if joint["type"] in ("revolute", "continuous"):
                motion = (rotation_about(axis, q), [0.0, 0.0, 0.0])
            elif joint["type"] == "prismatic":
                motion = (IDENTITY[0], [a * q for a in axis])
            else:
                motion = IDENTITY
            poses[joint["child"]] = compose(compose(poses[link], local), motion)
            stack.append(joint["child"])
    return poses


def distance(a, b):
    return math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b)))


class UrdfChecks(CliTestCase):
    """Shared by both groups: set cls.asf_path, cls.amc_path and cls.frames."""

    asf_path = amc_path = None
    frames = ()

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.urdf_path = os.path.join(cls.tmp.name, "skeleton.urdf")
        result = run("urdf", cls.asf_path, "--out", cls.urdf_path)
        assert result.returncode == 0, result.stderr
        with open(cls.urdf_path) as f:
            cls.urdf_text = f.read()
        cls.asf = read_asf(cls.asf_path)
        cls.scale = METRES_PER_INCH / cls.asf["length"]

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def worst_tip_error(self, urdf_text, scale, asf_path=None, amc_path=None):
        """Largest distance (URDF units) over the root and every bone tip and frame between the
        URDF's chain at the JointState positions and `mocap fk` (scaled); by default on the
        class's skeleton and motion."""
        asf_path, amc_path = asf_path or self.asf_path, amc_path or self.amc_path
        asf = read_asf(asf_path)
        amc_unit, amc_frames = read_amc(amc_path)
        fk = run("fk", asf_path, amc_path, "--json", "--frames", ",".join(map(str, self.frames)))
        self.assert_ok(fk)
        urdf = read_urdf(urdf_text)
        worst, compared = 0.0, 0
        for fk_frame in json.loads(fk.stdout)["frames"]:
            frame = amc_frames[fk_frame["frame"]]
            poses = link_poses(urdf, root_pose(asf, amc_unit, frame, scale),
                               joint_state(asf, amc_unit, frame, scale))
            worst = max(worst, distance(poses[urdf[0]][1], [v * scale for v in fk_frame["root"]]))
            for bone, tip in fk_frame["tips"].items():
                worst = max(worst, distance(poses[bone + "_tip"][1], [v * scale for v in tip]))
                compared += 1
        self.assertEqual(compared, len(self.frames) * len(asf["bones"]))
        return worst

    def test_check_urdf_accepts_it(self):
        check_urdf = shutil.which("check_urdf")
        if check_urdf is None:
            self.skipTest("check_urdf is not installed (Debian: liburdfdom-tools, "
                          "scripts/install-deps.sh installs it)")
        result = subprocess.run([check_urdf, self.urdf_path], capture_output=True, text=True,
                                timeout=60)
        self.assertEqual(result.returncode, 0, result.stdout + result.stderr)
        self.assertIn("Successfully Parsed XML", result.stdout)

    def test_fk_of_the_urdf_matches_mocap_fk_in_metres(self):
        worst = self.worst_tip_error(self.urdf_text, self.scale)
        self.assertLess(worst, TOLERANCE_M, f"URDF chain is {worst:.3g} m from `mocap fk`")

    def test_units_asf_keeps_the_skeleton_lengths(self):
        result = run("urdf", self.asf_path, "--units", "asf")
        self.assert_ok(result)
        worst = self.worst_tip_error(result.stdout, 1.0)
        self.assertLess(worst, TOLERANCE_M * 100, f"{worst:.3g} ASF units from `mocap fk`")

    def test_one_joint_per_dof_with_axis_and_limits(self):
        _, _, joints, links = read_urdf(self.urdf_text)
        self.assertEqual(len(links), len(set(links)), "link names repeat")
        expected = set()
        for name, bone in self.asf["bones"].items():
            for k, dof in enumerate(bone["dofs"]):
                if not dof.startswith("r"):
                    continue  # neither data set has translation or length dofs below the root
                joint = joints[f"{name}_{dof}"]
                expected.add(joint["name"])
                self.assertEqual(joint["axis"], list(UNIT[dof[1].upper()]), joint["name"])
                if bone["limits"]:
                    lower, upper = bone["limits"][k]
                    self.assertEqual(joint["type"], "revolute", joint["name"])
                    for got, want in zip(joint["limit"], (lower, upper)):
                        self.assertAlmostEqual(got, radians(want, self.asf["angle"]), places=12)
                else:
                    self.assertEqual(joint["type"], "continuous", joint["name"])
        moving = {name for name, joint in joints.items() if joint["type"] != "fixed"}
        self.assertEqual(moving, expected, "moving joints other than one per non-root dof")
        self.assertFalse([j for j in joints if j.startswith("root_")], "the root's pose is TF's")


BVH_WITH_SPACES = """HIERARCHY
ROOT Hips
{
  OFFSET 0 35 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Left Up Leg
  {
    OFFSET 3 -1 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT Left Leg
    {
      OFFSET 0 -17 0.5
      CHANNELS 3 Zrotation Xrotation Yrotation
      End Site
      {
        OFFSET 0 -16 0
      }
    }
  }
  JOINT Spine
  {
    OFFSET 0 4 0
    CHANNELS 3 Xrotation Yrotation Zrotation
    End Site
    {
      OFFSET 0 10 1
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.0333333
0 35 0 0 0 0 0 0 0 0 0 0 0 0 0
1.5 36 -2 10 -20 30 15 -40 5 -3 60 7 25 -35 12
"""
BVH_CHANNELS = [("Hips", ["Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation",
                          "Yrotation"]),
                ("Left Up Leg", ["Zrotation", "Xrotation", "Yrotation"]),
                ("Left Leg", ["Zrotation", "Xrotation", "Yrotation"]),
                ("Spine", ["Xrotation", "Yrotation", "Zrotation"])]


def documented_ros_name(name):
    """docs/urdf.md: bytes outside [A-Za-z0-9_] become '_', a leading digit gets a '_'."""
    name = "".join(c if c.isascii() and (c.isalnum() or c == "_") else "_" for c in name)
    return "_" + name if not name or name[0].isdigit() else name


class BvhChecks:
    """A BVH skeleton with spaces in its joint names and link bones ("Hips:Spine")."""

    def test_bvh_names_are_sanitised_and_fk_matches(self):
        with tempfile.TemporaryDirectory() as tmp:
            bvh = os.path.join(tmp, "spaces.bvh")
            with open(bvh, "w") as f:
                f.write(BVH_WITH_SPACES)
            result = run("urdf", bvh, "--units", "asf")
            self.assert_ok(result)
            fk = run("fk", bvh, "--json")
            self.assert_ok(fk)
            if shutil.which("check_urdf"):
                path = os.path.join(tmp, "spaces.urdf")
                with open(path, "w") as f:
                    f.write(result.stdout)
                check = subprocess.run(["check_urdf", path], capture_output=True, text=True)
                self.assertEqual(check.returncode, 0, check.stdout + check.stderr)
        urdf = read_urdf(result.stdout)
        self.assertEqual(urdf[0], "Hips")
        self.assertIn("Left_Up_Leg_rz", urdf[2])
        self.assertIn("Hips_Spine_tip", urdf[3])
        values = [line.split() for line in BVH_WITH_SPACES.splitlines()[-2:]]
        worst = 0.0
        for fk_frame, frame in zip(json.loads(fk.stdout)["frames"], values):
            numbers = iter(float(v) for v in frame)
            channels = {(joint, c): next(numbers) for joint, names in BVH_CHANNELS for c in names}
            # JointState: a joint's rotation channel C is "<joint>_r<c>", in radians.
            positions = {f"{documented_ros_name(joint)}_r{c[0].lower()}": math.radians(v)
                         for (joint, c), v in channels.items() if joint != "Hips"}
            # TF for the root: its position channels, then its rotations in file order, the
            # first channel outermost.
            rotation = IDENTITY[0]
            for c in BVH_CHANNELS[0][1][3:]:
                rotation = mat_mul(rotation, rotation_about(UNIT[c[0]],
                                                            math.radians(channels[("Hips", c)])))
            origin = [channels[("Hips", c + "position")] for c in "XYZ"]
            poses = link_poses(urdf, (rotation, origin), positions)
            worst = max(worst, distance(poses["Hips"][1], fk_frame["root"]))
            for bone, tip in fk_frame["tips"].items():
                worst = max(worst, distance(poses[documented_ros_name(bone) + "_tip"][1], tip))
        self.assertLess(worst, 1e-9, f"URDF chain is {worst:.3g} BVH units from `mocap fk`")


class SyntheticData(BvhChecks, UrdfChecks):
    """mocap synth's skeleton and run, a BVH skeleton, and the command line's errors."""

    @classmethod
    def setUpClass(cls):
        cls.synth_dir = tempfile.TemporaryDirectory()
        result = run("synth", "--out", cls.synth_dir.name)
        assert result.returncode == 0, result.stderr
        cls.asf_path = os.path.join(cls.synth_dir.name, "synth.asf")
        cls.amc_path = os.path.join(cls.synth_dir.name, "synth_run.amc")
        cls.frames = (0, 1, 57, 130, 311, 479)
        super().setUpClass()

    @classmethod
    def tearDownClass(cls):
        super().tearDownClass()
        cls.synth_dir.cleanup()

    def test_stdout_equals_out_file(self):
        result = run("urdf", self.asf_path)
        self.assert_ok(result)
        self.assertEqual(result.stdout, self.urdf_text)

    def test_bad_input(self):
        self.assert_bad_input(run("urdf", os.path.join(self.tmp.name, "missing.asf")),
                              "missing.asf")
        self.assert_bad_input(run("urdf", self.asf_path, "--units", "furlong"), "--units")
        self.assert_bad_input(run("urdf"))
        # A bone named like another bone's tip link: refused, naming the clash.
        with open(self.asf_path) as f:
            text = f.read().replace("name ltoes", "name lfoot_tip").replace("ltoes", "lfoot_tip")
        clash = os.path.join(self.tmp.name, "clash.asf")
        with open(clash, "w") as f:
            f.write(text)
        self.assert_bad_input(run("urdf", clash), "clash.asf", "two links named 'lfoot_tip'")

    def test_axis_frames_of_other_orders(self):
        """Axis lines in every other order, and rotation dofs listed `rz rx ry`, still reproduce
        mocap fk: the fixed joints carry L and L^-1 as roll-pitch-yaw, the revolute joints R."""
        with open(self.asf_path) as f:
            text = f.read()
        orders = iter(["ZYX", "YXZ", "XZY", "ZXY", "YZX"] * 10)
        lines = []
        for line in text.splitlines():
            words = line.split()
            if words and words[0] == "axis" and len(words) == 5 and words[4] == "XYZ":
                line = f"     axis 30 -50 {float(words[3]) + 70} {next(orders)}"
            if words and words[0] == "dof" and words[1:] == ["rx", "ry", "rz"]:
                line = "    dof rz rx ry"
            lines.append(line)
        asf_path = os.path.join(self.tmp.name, "orders.asf")
        with open(asf_path, "w") as f:
            f.write("\n".join(lines) + "\n")
        urdf = run("urdf", asf_path)
        self.assert_ok(urdf)
        worst = self.worst_tip_error(urdf.stdout, self.scale, asf_path=asf_path)
        self.assertLess(worst, TOLERANCE_M, f"URDF chain is {worst:.3g} m from `mocap fk`")


    def test_translation_dofs_are_prismatic_and_length_dofs_warned(self):
        """lfemur as `dof rx tx ry l tz rz` without limits: tx, tz become prismatic joints in the
        axis frame (the FK still matches with l = 0), l gets a warning and no joint."""
        with open(self.asf_path) as f:
            lines = f.read().splitlines()
        start = lines.index("     name lfemur")
        dof = next(i for i in range(start, len(lines)) if lines[i].split()[:1] == ["dof"])
        end = next(i for i in range(dof, len(lines)) if lines[i].strip() == "end")
        lines[dof:end] = ["    dof rx tx ry l tz rz"]
        asf_path = os.path.join(self.tmp.name, "translating.asf")
        with open(asf_path, "w") as f:
            f.write("\n".join(lines) + "\n")
        amc_path = os.path.join(self.tmp.name, "translating.amc")
        with open(self.amc_path) as src, open(amc_path, "w") as dst:
            for i, line in enumerate(src):
                words = line.split()
                if words[:1] == ["lfemur"]:
                    rx, ry, rz = words[1:]
                    line = f"lfemur {rx} {0.5 + i % 7 * 0.25} {ry} 0 {-0.75 + i % 5 * 0.5} {rz}\n"
                dst.write(line)
        result = run("urdf", asf_path)
        self.assert_ok(result)
        self.assertIn("warning", result.stderr)
        self.assertIn("lfemur", result.stderr)
        _, _, joints, _ = read_urdf(result.stdout)
        for name, axis in (("lfemur_tx", [1.0, 0.0, 0.0]), ("lfemur_tz", [0.0, 0.0, 1.0])):
            self.assertEqual(joints[name]["type"], "prismatic")
            self.assertEqual(joints[name]["axis"], axis)
        self.assertNotIn("lfemur_l", joints)
        self.assertEqual(joints["lfemur_rx"]["type"], "continuous")
        worst = self.worst_tip_error(result.stdout, self.scale, asf_path, amc_path)
        self.assertLess(worst, TOLERANCE_M, f"URDF chain is {worst:.3g} m from `mocap fk`")


class SharedData(UrdfChecks):
    """CMU subject 9, run 6 (its own skeleton)."""

    @classmethod
    def setUpClass(cls):
        if not have_data():
            return
        cls.asf_path = mocap_file("cmu_09/09-run.asf")
        cls.amc_path = mocap_file("cmu_09/09_06-run.amc")
        cls.frames = (0, 10, 25, 50, 75, 100, 120)
        super().setUpClass()

    @classmethod
    def tearDownClass(cls):
        if have_data():
            super().tearDownClass()

    def setUp(self):
        if not have_data():
            self.skipTest("shared data directory not found (--data / MOCAP_SHARED_DATA_DIR)")


if __name__ == "__main__":
    sys.exit(main(SyntheticData, SharedData))
