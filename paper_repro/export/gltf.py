r"""A glTF 2.0 material of the fitted maps on a quad of the sample's size (``paper-repro export
--format gltf``), and a structural validator of such files (:func:`validate`).

:func:`write_gltf` writes ``sample.gltf`` (JSON), ``sample.bin`` (the quad: positions, normals,
tangents, texture coordinates, indices) and PNG textures into a folder:

* **geometry**: the sample square, side in metres (``sample_size_units * setup.meters_per_unit``;
  in world units if the result records no ``meters_per_unit``), in glTF's Y-up frame: the
  project's (x, y, z) is glTF's (x, -z, y) -- the sample lies in glTF's XZ plane, normal +Y, and
  its +y edge (the image's top, row 0) towards -Z. Texture coordinates follow glTF (origin at the
  image's first pixel, v down the rows); the tangent is +x (w = +1), so the bitangent
  ``cross(normal, tangent)`` is the project's +y, up the image: the normal map's OpenGL ("Y+")
  convention, as glTF requires.
* **material** (``pbrMetallicRoughness``, ``metallicFactor`` 0): ``baseColorTexture`` = the
  diffuse albedo :math:`a_d`, sRGB-encoded 8-bit (clipped to [0, 1]);
  ``metallicRoughnessTexture`` G = roughness :math:`\sqrt{\alpha_{GGX}}` (linear 8-bit), the GGX
  alpha fitted to App. C's two-Gaussian lobe (:func:`paper_repro.export.textures.ggx_alpha`), B
  = 0 (metallic); ``normalTexture`` = :math:`(n + 1)/2` (linear 8-bit); ``KHR_materials_ior``
  (ior = 1.6488, the dielectric whose :math:`F_0` is the paper's 0.06) and
  ``KHR_materials_specular`` (``specularColorTexture`` x ``specularColorFactor`` =
  :math:`a_s / F_0`, so that the dielectric's :math:`F_0` is :math:`a_s`, the normal-incidence
  specular albedo).

**What the two-lobe model loses here** (README.md): one GGX lobe replaces the two Gaussians
(relative :math:`L_2` error of the slope density 7-33 % over :math:`\gamma` = 1.5-6, 21 % at
:math:`\gamma = 1`; GGX's tails are heavier than a single Gaussian's and lighter than a strongly
kurtotic mixture's narrow core); glTF's Fresnel is Schlick's from :math:`F_0 = a_s` to
:math:`F_{90} = 1` (the project's is :math:`a_s F(\theta)/F_0`, which scales Schlick's rise with
:math:`a_s/F_0`), and it darkens the diffuse layer by :math:`1 - F` (about :math:`1 - a_s`),
which the model does not; an importer without the two extensions uses :math:`F_0 = 0.04`
whatever :math:`a_s`; albedos above 1 are clipped and every map is quantised to 8 bits
(roughness steps of 1/255); the monitor's and camera's units are lost (the albedos are taken as
the reflectances they are relative to the calibration sheet). The kurtosis survives only through
the GGX fit.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..model.fresnel import F0
from . import textures as tx
from ..model.fresnel import dielectric_eta

GLTF_FILES = ("sample.gltf", "sample.bin", "textures/base_color.png", "textures/metallic_roughness.png", "textures/normal.png",
              "textures/specular_color.png")
"""The files :func:`write_gltf` writes (relative to its folder)."""

FLOAT, UINT16 = 5126, 5123
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963
COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
COMPONENT_BYTES = {5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4}
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _srgb(x) -> np.ndarray:
    x = np.clip(np.asarray(x, np.float64), 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055)


def _png(path: Path, img) -> None:
    from PIL import Image  # lazy: only PNG files need it

    Image.fromarray(np.round(np.clip(img, 0, 1) * 255).astype(np.uint8), mode="RGB").save(path)


def quad(size: float) -> dict:
    """The sample square of side ``size`` in glTF's frame (module doc): positions, normals,
    tangents (4, ...) float32, texture coordinates (4, 2), indices (6,) uint16 (counter-clockwise
    seen from +Y)."""
    h = size / 2
    xy = np.array([[-h, h], [h, h], [h, -h], [-h, -h]])  # the image's top-left, top-right, bottom-right, bottom-left
    pos = np.stack([xy[:, 0], np.zeros(4), -xy[:, 1]], -1)
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float64)
    return {"POSITION": pos.astype(np.float32), "NORMAL": np.tile(np.float32([0, 1, 0]), (4, 1)),
            "TANGENT": np.tile(np.float32([1, 0, 0, 1]), (4, 1)), "TEXCOORD_0": uv.astype(np.float32),
            "indices": np.array([0, 3, 2, 0, 2, 1], np.uint16)}


def write_gltf(ds, out_dir, overwrite: bool = False) -> Path:
    """Write the glTF quad and material of result ``ds`` into ``out_dir`` (module doc); returns
    the ``.gltf`` path. Existing files of :data:`GLTF_FILES` are replaced only with ``overwrite``."""

    out_dir = Path(out_dir)
    files = [out_dir / f for f in GLTF_FILES]
    tx.refuse_clash(files, out_dir, overwrite)
    (out_dir / "textures").mkdir(parents=True, exist_ok=True)
    size_m = tx.sample_size_m(ds)
    size = size_m if size_m is not None else tx.sample_size_units(ds)

    a_s = np.asarray(ds.a_s.values, np.float64)
    spec_factor = np.maximum(a_s.reshape(-1, 3).max(0) / F0, 1e-6)
    roughness = np.sqrt(np.clip(tx.result_ggx_alpha(ds), 0, 1))
    _png(out_dir / "textures" / "base_color.png", _srgb(ds.a_d.values))
    _png(out_dir / "textures" / "metallic_roughness.png", np.stack([np.zeros_like(roughness), roughness, np.zeros_like(roughness)], -1))
    _png(out_dir / "textures" / "normal.png", tx.tangent_normal(ds.normal.values))
    _png(out_dir / "textures" / "specular_color.png", _srgb(a_s / F0 / spec_factor))

    q = quad(size)
    blobs, views, accessors = [], [], []
    offset = 0
    for name in ("POSITION", "NORMAL", "TANGENT", "TEXCOORD_0", "indices"):
        a = q[name]
        raw = a.tobytes()
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(raw), "target": ELEMENT_ARRAY_BUFFER if name == "indices" else ARRAY_BUFFER})
        acc = {"bufferView": len(views) - 1, "componentType": UINT16 if name == "indices" else FLOAT, "count": int(a.shape[0]),
               "type": "SCALAR" if a.ndim == 1 else f"VEC{a.shape[1]}"}
        if name == "POSITION":
            acc["min"], acc["max"] = a.min(0).astype(float).tolist(), a.max(0).astype(float).tolist()
        accessors.append(acc)
        pad = (-len(raw)) % 4
        blobs.append(raw + b"\0" * pad)
        offset += len(raw) + pad
    buffer = b"".join(blobs)
    (out_dir / "sample.bin").write_bytes(buffer)

    images = ["base_color", "metallic_roughness", "normal", "specular_color"]
    sample = ds.attrs.get("capture", {}).get("sample", "sample")
    doc = {
        "asset": {"version": "2.0", "generator": "paper-repro export --format gltf",
                  "copyright": "", "extras": {"units": "metres" if size_m is not None else "world units (metres unknown)"}},
        "extensionsUsed": ["KHR_materials_ior", "KHR_materials_specular"],
        "scene": 0,
        "scenes": [{"name": str(sample), "nodes": [0]}],
        "nodes": [{"name": f"{sample} sample", "mesh": 0}],
        "meshes": [{"name": "sample", "primitives": [{
            "attributes": {"POSITION": 0, "NORMAL": 1, "TANGENT": 2, "TEXCOORD_0": 3}, "indices": 4, "material": 0, "mode": 4}]}],
        "materials": [{
            "name": f"{sample} SVBRDF",
            "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "baseColorFactor": [1.0, 1.0, 1.0, 1.0],
                                     "metallicFactor": 0.0, "roughnessFactor": 1.0, "metallicRoughnessTexture": {"index": 1}},
            "normalTexture": {"index": 2, "scale": 1.0},
            "extensions": {"KHR_materials_ior": {"ior": round(dielectric_eta(), 6)},
                           "KHR_materials_specular": {"specularFactor": 1.0, "specularColorFactor": spec_factor.round(6).tolist(),
                                                      "specularColorTexture": {"index": 3}}},
        }],
        "textures": [{"sampler": 0, "source": i} for i in range(len(images))],
        "images": [{"uri": f"textures/{n}.png", "mimeType": "image/png", "name": n} for n in images],
        "samplers": [{"magFilter": 9729, "minFilter": 9987, "wrapS": 33071, "wrapT": 33071}],
        "buffers": [{"uri": "sample.bin", "byteLength": len(buffer)}],
        "bufferViews": views,
        "accessors": accessors,
    }
    path = out_dir / "sample.gltf"
    path.write_text(json.dumps(doc, indent=1))
    return path


def _texture_infos(material: dict):
    """(where, textureInfo) of every texture reference of a material, extensions included."""
    pbr = material.get("pbrMetallicRoughness", {})
    for k in ("baseColorTexture", "metallicRoughnessTexture"):
        if k in pbr:
            yield f"pbrMetallicRoughness.{k}", pbr[k]
    for k in ("normalTexture", "occlusionTexture", "emissiveTexture"):
        if k in material:
            yield k, material[k]
    for ext, body in material.get("extensions", {}).items():
        for k, v in body.items():
            if isinstance(v, dict) and "index" in v:
                yield f"extensions.{ext}.{k}", v


def _read_accessor(doc: dict, i: int, buffers: list[bytes]) -> np.ndarray:
    acc = doc["accessors"][i]
    view = doc["bufferViews"][acc["bufferView"]]
    dtype = {FLOAT: "<f4", UINT16: "<u2", 5125: "<u4", 5121: "u1"}[acc["componentType"]]
    n = COMPONENTS[acc["type"]]
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    data = np.frombuffer(buffers[view["buffer"]], dtype=dtype, count=acc["count"] * n, offset=start)
    return data.reshape(acc["count"], n) if n > 1 else data


def validate(path) -> list[str]:
    """Problems with a ``.gltf`` file against the glTF 2.0 specification's structural
    requirements (empty when none): ``asset.version`` "2.0"; every index (scene, node, mesh,
    accessor, bufferView, buffer, material, texture, image, sampler) in range; accessors inside
    their bufferViews and those inside their buffers, offsets aligned to the component size,
    ``POSITION`` with min and max equal to its data, unit normals and tangents (w = +-1),
    triangle indices below the vertex count, vertex bufferViews shared only with a
    ``byteStride``; buffers and images present (PNG or JPEG by signature); every texture's
    ``texCoord`` set among the primitive's attributes; ``extensionsUsed`` naming every extension
    used and ``extensionsRequired`` among them. Not a replacement for the Khronos validator:
    it checks what this exporter could get wrong."""
    path = Path(path)
    problems: list[str] = []
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        return [f"{path}: not readable JSON ({exc})"]
    if doc.get("asset", {}).get("version") != "2.0":
        problems.append(f"asset.version is {doc.get('asset', {}).get('version')!r}, must be '2.0'")
    count = {k: len(doc.get(k, [])) for k in ("scenes", "nodes", "meshes", "accessors", "bufferViews", "buffers", "materials",
                                              "textures", "images", "samplers")}

    def index_ok(where: str, kind: str, i) -> bool:
        if not (isinstance(i, int) and 0 <= i < count[kind]):
            problems.append(f"{where} = {i!r} is not an index into {kind} ({count[kind]})")
            return False
        return True

    if "scene" in doc:
        index_ok("scene", "scenes", doc["scene"])
    for si, sc in enumerate(doc.get("scenes", [])):
        for n in sc.get("nodes", []):
            index_ok(f"scenes[{si}].nodes", "nodes", n)
    for ni, node in enumerate(doc.get("nodes", [])):
        if "mesh" in node:
            index_ok(f"nodes[{ni}].mesh", "meshes", node["mesh"])
        for c in node.get("children", []):
            index_ok(f"nodes[{ni}].children", "nodes", c)

    buffers: list[bytes] = []
    for bi, buf in enumerate(doc.get("buffers", [])):
        data = b""
        uri = buf.get("uri")
        if uri is None or uri.startswith("data:"):
            problems.append(f"buffers[{bi}] has no external uri (this validator reads files only)")
        elif not (path.parent / uri).is_file():
            problems.append(f"buffers[{bi}].uri {uri} does not exist")
        else:
            data = (path.parent / uri).read_bytes()
            if len(data) < buf.get("byteLength", -1):
                problems.append(f"buffers[{bi}]: {uri} holds {len(data)} bytes, byteLength says {buf.get('byteLength')}")
        if not isinstance(buf.get("byteLength"), int) or buf["byteLength"] < 1:
            problems.append(f"buffers[{bi}].byteLength must be a positive integer")
        buffers.append(data)
    for vi, view in enumerate(doc.get("bufferViews", [])):
        if index_ok(f"bufferViews[{vi}].buffer", "buffers", view.get("buffer")):
            end = view.get("byteOffset", 0) + view.get("byteLength", 0)
            if end > doc["buffers"][view["buffer"]].get("byteLength", 0):
                problems.append(f"bufferViews[{vi}] ends at byte {end}, past its buffer's byteLength")
        if view.get("target") not in (None, ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER):
            problems.append(f"bufferViews[{vi}].target {view.get('target')} is not 34962 or 34963")
        if "byteStride" in view and not (4 <= view["byteStride"] <= 252 and view["byteStride"] % 4 == 0):
            problems.append(f"bufferViews[{vi}].byteStride {view['byteStride']} must be a multiple of 4 in [4, 252]")
    for ai, acc in enumerate(doc.get("accessors", [])):
        if acc.get("componentType") not in COMPONENT_BYTES or acc.get("type") not in COMPONENTS:
            problems.append(f"accessors[{ai}] has an invalid componentType or type")
            continue
        if not isinstance(acc.get("count"), int) or acc["count"] < 1:
            problems.append(f"accessors[{ai}].count must be >= 1")
            continue
        if not index_ok(f"accessors[{ai}].bufferView", "bufferViews", acc.get("bufferView")):
            continue
        view = doc["bufferViews"][acc["bufferView"]]
        comp = COMPONENT_BYTES[acc["componentType"]]
        elem = comp * COMPONENTS[acc["type"]]
        stride = view.get("byteStride", elem)
        off = acc.get("byteOffset", 0)
        if off % comp or (view.get("byteOffset", 0) + off) % comp:
            problems.append(f"accessors[{ai}] byte offset is not a multiple of its component size {comp}")
        if off + stride * (acc["count"] - 1) + elem > view.get("byteLength", 0):
            problems.append(f"accessors[{ai}] runs past its bufferView ({acc['count']} x {elem} bytes from {off})")
    users: dict[int, list[int]] = {}
    for mi_, mesh in enumerate(doc.get("meshes", [])):
        for pi, prim in enumerate(mesh.get("primitives", [])):
            where = f"meshes[{mi_}].primitives[{pi}]"
            attrs = prim.get("attributes", {})
            if "POSITION" not in attrs:
                problems.append(f"{where} has no POSITION")
            if not all(index_ok(f"{where}.attributes.{k}", "accessors", v) for k, v in attrs.items()):
                continue
            for k, v in attrs.items():
                if doc["accessors"][v].get("bufferView") is not None and doc["accessors"][v]["bufferView"] < count["bufferViews"]:
                    users.setdefault(doc["accessors"][v]["bufferView"], []).append(v)
            try:
                data = {k: _read_accessor(doc, v, buffers) for k, v in attrs.items()}
            except (ValueError, KeyError, IndexError) as exc:
                problems.append(f"{where}: attribute data not readable ({exc})")
                continue
            n_vert = {len(v) for v in data.values()}
            if len(n_vert) != 1:
                problems.append(f"{where}: attributes of different counts {sorted(n_vert)}")
            pos_acc = doc["accessors"][attrs["POSITION"]]
            if "min" not in pos_acc or "max" not in pos_acc:
                problems.append(f"{where}: the POSITION accessor must define min and max")
            elif not (np.allclose(pos_acc["min"], data["POSITION"].min(0), atol=1e-6) and np.allclose(pos_acc["max"], data["POSITION"].max(0), atol=1e-6)):
                problems.append(f"{where}: POSITION min/max differ from the data")
            if "NORMAL" in data and not np.allclose(np.linalg.norm(data["NORMAL"], axis=-1), 1, atol=1e-5):
                problems.append(f"{where}: NORMAL vectors are not unit length")
            if "TANGENT" in data and (not np.allclose(np.linalg.norm(data["TANGENT"][:, :3], axis=-1), 1, atol=1e-5)
                                      or not np.all(np.abs(data["TANGENT"][:, 3]) == 1)):
                problems.append(f"{where}: TANGENT must be unit xyz with w = +1 or -1")
            if "indices" in prim and index_ok(f"{where}.indices", "accessors", prim["indices"]):
                idx = _read_accessor(doc, prim["indices"], buffers)
                if idx.size and int(idx.max()) >= min(n_vert):
                    problems.append(f"{where}: an index {int(idx.max())} is past the {min(n_vert)} vertices")
                if prim.get("mode", 4) == 4 and idx.size % 3:
                    problems.append(f"{where}: {idx.size} triangle indices, not a multiple of 3")
            if "material" in prim and index_ok(f"{where}.material", "materials", prim["material"]):
                for tw, info in _texture_infos(doc["materials"][prim["material"]]):
                    if f"TEXCOORD_{info.get('texCoord', 0)}" not in attrs:
                        problems.append(f"{where}: material texture {tw} uses TEXCOORD_{info.get('texCoord', 0)}, which it lacks")
    for v, accs in users.items():
        if len(set(accs)) > 1 and "byteStride" not in doc["bufferViews"][v]:
            problems.append(f"bufferViews[{v}] is shared by vertex accessors {sorted(set(accs))} without a byteStride")
    used = set()
    for mi_, mat in enumerate(doc.get("materials", [])):
        used |= set(mat.get("extensions", {}))
        for where, info in _texture_infos(mat):
            index_ok(f"materials[{mi_}].{where}.index", "textures", info.get("index"))
    for ti, tex in enumerate(doc.get("textures", [])):
        if "source" in tex:
            index_ok(f"textures[{ti}].source", "images", tex["source"])
        if "sampler" in tex:
            index_ok(f"textures[{ti}].sampler", "samplers", tex["sampler"])
    for ii, img in enumerate(doc.get("images", [])):
        uri = img.get("uri")
        if uri is None:
            if "bufferView" not in img:
                problems.append(f"images[{ii}] has neither uri nor bufferView")
            continue
        f = path.parent / uri
        if not f.is_file():
            problems.append(f"images[{ii}].uri {uri} does not exist")
            continue
        head = f.read_bytes()[:8]
        if not (head == PNG_SIGNATURE or head[:3] == b"\xff\xd8\xff"):
            problems.append(f"images[{ii}]: {uri} is neither PNG nor JPEG")
        elif img.get("mimeType") not in (None, "image/png" if head == PNG_SIGNATURE else "image/jpeg"):
            problems.append(f"images[{ii}].mimeType {img.get('mimeType')} does not match the file")
    for k in ("nodes", "scenes", "meshes"):
        for item in doc.get(k, []):
            used |= set(item.get("extensions", {}))
    declared = set(doc.get("extensionsUsed", []))
    if used - declared:
        problems.append(f"extensions used but not in extensionsUsed: {sorted(used - declared)}")
    if set(doc.get("extensionsRequired", [])) - declared:
        problems.append("extensionsRequired names extensions missing from extensionsUsed")
    return problems
