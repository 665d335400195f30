"""Import a glTF written by ``paper-repro export RESULT --format gltf`` into Blender and print what
Blender built (the mesh, its size, and which textures feed the Principled BSDF's inputs).

Blender is not a dependency of this project: run it in an environment of its own,
``python -m venv blender && blender/bin/pip install bpy && blender/bin/python docs/blender_check.py DIR/sample.gltf``.
"""
import sys, json
import bpy
path = sys.argv[1]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=path)
out = {"objects": [], "materials": {}}
for ob in bpy.context.scene.objects:
    d = {"name": ob.name, "type": ob.type}
    if ob.type == "MESH":
        me = ob.data
        d["vertices"] = len(me.vertices); d["dimensions_m"] = [round(v, 4) for v in ob.dimensions]
        d["uv_layers"] = [uv.name for uv in me.uv_layers]
    out["objects"].append(d)
for mat in bpy.data.materials:
    nodes = mat.node_tree.nodes
    bsdf = next(n for n in nodes if n.type == "BSDF_PRINCIPLED")
    links = {}
    for inp in bsdf.inputs:
        if inp.is_linked:
            src = inp.links[0].from_node
            chain = [src.type]
            # follow to an image texture if there is one
            n = src
            for _ in range(3):
                ins = [i for i in n.inputs if i.is_linked]
                if n.type == "TEX_IMAGE" or not ins: break
                n = ins[0].links[0].from_node; chain.append(n.type)
            img = n.image.name if n.type == "TEX_IMAGE" and n.image else None
            links[inp.name] = {"chain": chain, "image": img, "colorspace": n.image.colorspace_settings.name if img else None}
    out["materials"][mat.name] = {"linked_inputs": links, "metallic": bsdf.inputs["Metallic"].default_value}
print("BLENDER_REPORT " + json.dumps(out))
