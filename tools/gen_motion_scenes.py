#!/usr/bin/env python3
"""Generate the animated scenes of scenes/ whose keys are too many to write by hand.

    python3 tools/gen_motion_scenes.py     # writes scenes/seed_orbit.json

* seed_orbit.json: the paper's proposal -- seed_case1.json with the camera orbiting the two
  spheres once over 48 frames at 24 fps (2 s of scene time), 180-degree shutter, always looking
  at the spheres' midpoint. The camera is keyed by `look_at` every half frame (97 keys): between
  keys the position is lerped along the chord, which stays within R(1 - cos(pi/96)) = 0.05 % of
  the orbit's radius of the circle, and the orientation is slerped, so the orbit stays circular.
"""
import copy
import json
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))
SCENES = os.path.join(HERE, "..", "scenes")


def seed_orbit():
    with open(os.path.join(SCENES, "seed_case1.json")) as f:
        scene = json.load(f)
    scene = copy.deepcopy(scene)
    fps, frames = 24, 48
    duration = frames / fps
    target = [-0.1, -0.15, 0.0]  # the spheres' midpoint, seed_case1's target
    start = [0.0, 0.0, 1.0]  # seed_case1's camera position
    dx, dz = start[0] - target[0], start[2] - target[2]
    radius = math.hypot(dx, dz)
    phi0 = math.atan2(dx, dz)
    height = start[1]
    keys = []
    n = 2 * frames  # two keys per frame
    for k in range(n + 1):
        t = duration * k / n
        phi = phi0 + 2 * math.pi * k / n
        origin = [target[0] + radius * math.sin(phi), height, target[2] + radius * math.cos(phi)]
        keys.append({
            "time": round(t, 9),
            "to_world": [{"look_at": {"origin": [round(v, 7) for v in origin],
                                      "target": target, "up": [0, 1, 0]}}],
        })
    sensor = scene["sensor"]
    sensor["to_world"] = {"keys": keys}
    scene["animation"] = {"fps": fps, "frames": frames, "shutter_angle": 180}
    return scene


def main():
    path = os.path.join(SCENES, "seed_orbit.json")
    scene = seed_orbit()
    keys = scene["sensor"]["to_world"]["keys"]
    body = json.dumps({k: v for k, v in scene.items()}, indent=2)
    # Compact the keys: one per line.
    compact = ",\n".join("        " + json.dumps(k) for k in keys)
    body = body.replace(json.dumps({"keys": keys}, indent=2).replace("\n", "\n    "),
                        "{\n      \"keys\": [\n" + compact + "\n      ]\n    }")
    json.loads(body)  # still valid
    with open(path, "w") as f:
        f.write(body + "\n")
    print(f"wrote {path}: {len(keys)} camera keys")


if __name__ == "__main__":
    main()
