#!/usr/bin/env python3
"""Independent reference numbers for the Baxter left arm, read straight from the URDF.

Usage: python3 scripts/baxter_reference.py [tests/fixtures/baxter/baxter.urdf]

Pure standard library (no numpy). Walks the URDF tree from `torso` through every
joint (fixed ones included) at the zero configuration and prints the numbers that
src/system/arm tests compare against. Written for this project; not part of the
build.
"""
import math
import sys
import xml.etree.ElementTree as ET

LEFT = ["left_s0", "left_s1", "left_e0", "left_e1", "left_w0", "left_w1", "left_w2"]


def floats(s):
    return [float(v) for v in s.split()]


def rpy_matrix(r, p, y):
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    # URDF: R = Rz(yaw) Ry(pitch) Rx(roll)
    return [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]


def mat_mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def mat_vec(a, v):
    return [sum(a[i][k] * v[k] for k in range(3)) for i in range(3)]


def main(path):
    root = ET.parse(path).getroot()
    links = {l.get("name"): l for l in root.findall("link")}
    joints = root.findall("joint")
    children = {}
    for j in joints:
        children.setdefault(j.find("parent").get("link"), []).append(j)

    # Frames of every link below torso at q = 0 (all joints at their origin).
    frames = {"torso": ([[1, 0, 0], [0, 1, 0], [0, 0, 1]], [0.0, 0.0, 0.0])}
    joint_pos = {}
    stack = ["torso"]
    while stack:
        parent = stack.pop()
        rp, pp = frames[parent]
        for j in children.get(parent, []):
            o = j.find("origin")
            xyz = floats(o.get("xyz", "0 0 0"))
            rpy = floats(o.get("rpy", "0 0 0"))
            child = j.find("child").get("link")
            p = [pp[i] + mat_vec(rp, xyz)[i] for i in range(3)]
            frames[child] = (mat_mul(rp, rpy_matrix(*rpy)), p)
            joint_pos[j.get("name")] = p
            stack.append(child)

    # The arm: every link in the subtree below left_s0's child.
    arm = []
    stack = ["left_upper_shoulder"]
    while stack:
        l = stack.pop()
        arm.append(l)
        stack.extend(j.find("child").get("link") for j in children.get(l, []))

    def mass(l):
        m = links[l].find("inertial/mass")
        return float(m.get("value")) if m is not None else 0.0

    total = sum(mass(l) for l in arm)
    real = [l for l in arm if mass(l) > 1e-3]
    real_total = sum(mass(l) for l in real)
    com = [0.0, 0.0, 0.0]
    for l in real:
        r, p = frames[l]
        c = floats(links[l].find("inertial/origin").get("xyz"))
        w = [p[i] + mat_vec(r, c)[i] for i in range(3)]
        com = [com[i] + mass(l) * w[i] for i in range(3)]
    com = [c / real_total for c in com]

    s0, w2 = joint_pos["left_s0"], joint_pos["left_w2"]
    hand = frames["left_hand"][1]
    print(f"links in arm subtree: {len(arm)}, with mass > 1e-3 kg: {sorted(real)}")
    print(f"total arm mass (all links)           = {total:.10f}")
    print(f"total arm mass (placeholders dropped) = {real_total:.10f}")
    print(f"left_s0 origin in torso              = {s0}")
    print(f"left_w2 origin in torso              = {w2}")
    print(f"left_hand origin in torso            = {hand}")
    print(f"|s0 - w2| at q = 0                   = {math.dist(s0, w2):.12f}")
    print(f"arm COM in torso at q = 0 (real links) = {com}")
    for name in LEFT:
        print(f"{name} origin in torso = {joint_pos[name]}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "tests/fixtures/baxter/baxter.urdf")
