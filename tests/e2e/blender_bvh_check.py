# Blender-side half of tests/e2e/blender_import.sh: import a BVH written by
# doppel-solve --bvh-out with Blender's own importer and check that the
# armature replays the solved motion: bone heads and bone rotations. Run as
#   blender --background --factory-startup --python blender_bvh_check.py -- \
#       solved.bvh solved_posture.jsonl
# Prints one "blender-check: ..." line; exits 1 on any failure.
import builtins
import json
import sys

import math

import bpy
from mathutils import Matrix, Vector

# Debian 12's Blender 3.4 BVH importer opens files with mode 'rU', which its
# Python 3.11 rejects; 'U' has meant nothing since Python 3, so drop it.
_open = builtins.open


def _open_without_u(file, mode="r", *args, **kwargs):
    return _open(file, mode.replace("U", ""), *args, **kwargs)


builtins.open = _open_without_u


def fail(msg):
    print("blender-check: FAIL: " + msg)
    sys.stdout.flush()
    sys.exit(1)


argv = sys.argv[sys.argv.index("--") + 1:]
bvh_path, posture_path = argv[0], argv[1]
bpy.ops.wm.read_factory_settings(use_empty=True)
result = bpy.ops.import_anim.bvh(filepath=bvh_path, global_scale=1.0, frame_start=1,
                                 use_fps_scale=False, rotate_mode="NATIVE",
                                 axis_forward="-Z", axis_up="Y")
if result != {"FINISHED"}:
    fail("import returned %s" % result)
armatures = [o for o in bpy.data.objects if o.type == "ARMATURE"]
if len(armatures) != 1:
    fail("%d armatures imported, expected 1" % len(armatures))
arm = armatures[0]
records = [json.loads(line) for line in _open(posture_path)]
names = set(records[0]["origins"])
bones = set(b.name for b in arm.data.bones)
if bones != names:
    fail("bones %s differ from the 20 segments %s" % (sorted(bones), sorted(names)))
action = arm.animation_data.action
frames = int(action.frame_range[1] - action.frame_range[0] + 1)
if frames != len(records):
    fail("%d frames imported, %d solved" % (frames, len(records)))
worst = 0.0
checked = 0
for i in range(0, len(records), max(1, len(records) // 25)):
    bpy.context.scene.frame_set(1 + i)
    for name, p in records[i]["origins"].items():
        h = arm.matrix_world @ arm.pose.bones[name].head
        # Blender is Z-up: BVH/world (x, y, z) is Blender (x, -z, y).
        d = ((h.x - p[0]) ** 2 + (h.y + p[2]) ** 2 + (h.z - p[1]) ** 2) ** 0.5
        worst = max(worst, d)
        checked += 1
if worst > 0.001:
    fail("bone heads up to %.4f m from the solved segment origins" % worst)

# Rotations too (leaves and twist included): each bone's world rotation away
# from its rest pose must be the segment's world rotation from the solved
# posture (root rotation and joint rotation vectors chained parent to child).
PARENT = {"abdomen": "pelvis", "chest": "abdomen", "head": "chest",
          "lclavicle": "chest", "lupperarm": "lclavicle", "lforearm": "lupperarm", "lhand": "lforearm",
          "rclavicle": "chest", "rupperarm": "rclavicle", "rforearm": "rupperarm", "rhand": "rforearm",
          "lthigh": "pelvis", "lshin": "lthigh", "lfoot": "lshin", "ltoe": "lfoot",
          "rthigh": "pelvis", "rshin": "rthigh", "rfoot": "rshin", "rtoe": "rfoot"}
ORDER = ["pelvis"] + list(PARENT)
to_blender = Matrix(((1, 0, 0), (0, 0, -1), (0, 1, 0)))  # BVH/world (x, y, z) -> (x, -z, y)


def rotvec_matrix(v):
    v = Vector(v)
    angle = v.length
    if angle < 1e-12:
        return Matrix.Identity(3)
    return Matrix.Rotation(angle, 3, v / angle)


worst_angle = 0.0
rotations = 0
for i in range(0, len(records), max(1, len(records) // 25)):
    bpy.context.scene.frame_set(1 + i)
    rec = records[i]
    world = {"pelvis": rotvec_matrix(rec["root"]["q"])}
    for name in ORDER[1:]:
        world[name] = world[PARENT[name]] @ rotvec_matrix(rec["joints"][name])
    for name in ORDER:
        pose = (arm.matrix_world @ arm.pose.bones[name].matrix).to_3x3()
        rest = (arm.matrix_world @ arm.data.bones[name].matrix_local).to_3x3()
        have = pose @ rest.inverted()
        want = to_blender @ world[name] @ to_blender.transposed()
        diff = (have @ want.transposed()).to_quaternion()
        worst_angle = max(worst_angle, abs(diff.angle if diff.angle <= math.pi else 2 * math.pi - diff.angle))
        rotations += 1
if worst_angle > 1e-3:
    fail("bone rotations up to %.5f rad from the solved segment rotations" % worst_angle)
print("blender-check: ok: %d bones, %d frames, %d bone heads within %.6f m of the solved origins, "
      "%d bone rotations within %.6f rad" % (len(bones), frames, checked, worst, rotations, worst_angle))
