# Run by test_blender_client.cc: blender -b --factory-startup --python THIS -- FILE
# Imports one OBJ or glTF into an empty Blender scene and prints one line,
# AEROSCAN_IMPORT {"faces": N, "materials": M, "images": [[name, w, h], ...]}.
import json
import sys

import numpy

# Debian 12's Blender 3.4 glTF importer still names numpy.bool, which
# Debian's numpy 1.24 no longer has; the alias is the builtin it stood for.
if not hasattr(numpy, "bool"):
    numpy.bool = bool

import bpy

path = sys.argv[sys.argv.index("--") + 1]
bpy.ops.wm.read_factory_settings(use_empty=True)
if path.endswith(".obj"):
    bpy.ops.wm.obj_import(filepath=path)
else:
    bpy.ops.import_scene.gltf(filepath=path)
faces = 0
materials = set()
for o in bpy.data.objects:
    if o.type == "MESH":
        faces += len(o.data.polygons)
        materials.update(m.name for m in o.data.materials if m)
images = sorted([im.name, im.size[0], im.size[1]] for im in bpy.data.images if im.size[0] > 0)
print("AEROSCAN_IMPORT " + json.dumps({"faces": faces, "materials": len(materials), "images": images}))
