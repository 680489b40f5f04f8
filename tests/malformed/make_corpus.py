#!/usr/bin/env python3
"""Writes the malformed-input corpus of tests/malformed (and lists it in EXPECTED.tsv with
what each file must produce). Every file is small and hand-built here, so the corpus is
reproducible: run `python3 make_corpus.py` in this folder. Draco cases are derived from
google/draco's own test files in tests/fixtures/draco."""
import json, os, random, struct, sys

here = os.path.dirname(os.path.abspath(__file__))
draco_dir = os.path.join(here, '..', 'fixtures', 'draco')
rows = []


def put(name, data, expect):
    with open(os.path.join(here, name), 'wb') as f:
        f.write(data if isinstance(data, bytes) else data.encode())
    rows.append((name, expect))


def pad4(b, fill=b' '):
    return b + fill * ((4 - len(b) % 4) % 4)


def glb(doc, bin_data=b'', length_delta=0, json_len_delta=0, bin_len_delta=0, magic=b'glTF', version=2, raw_json=None):
    j = pad4(raw_json if raw_json is not None else json.dumps(doc).encode())
    b = pad4(bin_data, b'\0')
    out = struct.pack('<II', len(j) + json_len_delta, 0x4E4F534A) + j
    if bin_data:
        out += struct.pack('<II', len(b) + bin_len_delta, 0x004E4942) + b
    return magic + struct.pack('<II', version, 12 + len(out) + length_delta) + out


def triangle_doc(count=3, index_count=3, view_len=None, index_value=2, stride=None, extra=None):
    positions = struct.pack('<9f', 0, 0, 0, 1, 0, 0, 0, 1, 0)
    indices = struct.pack('<3H', 0, 1, index_value) + b'\0\0'
    bin_data = positions + indices
    pos_view = {'buffer': 0, 'byteOffset': 0, 'byteLength': 36 if view_len is None else view_len}
    if stride is not None:
        pos_view['byteStride'] = stride
    doc = {
        'asset': {'version': '2.0'}, 'scene': 0, 'scenes': [{'nodes': [0]}], 'nodes': [{'mesh': 0}],
        'meshes': [{'primitives': [{'attributes': {'POSITION': 0}, 'indices': 1}]}],
        'accessors': [
            {'bufferView': 0, 'componentType': 5126, 'count': count, 'type': 'VEC3', 'min': [0, 0, 0], 'max': [1, 1, 0]},
            {'bufferView': 1, 'componentType': 5123, 'count': index_count, 'type': 'SCALAR'}],
        'bufferViews': [pos_view, {'buffer': 0, 'byteOffset': 36, 'byteLength': 6}],
        'buffers': [{'byteLength': len(bin_data)}]}
    if extra:
        extra(doc)
    return doc, bin_data


# ---- GLB container
d, b = triangle_doc()
valid = glb(d, b)
put('glb_empty.glb', b'', 'error:empty input')
put('glb_truncated_header.glb', b'glTF\x02\x00', 'error:GLB header truncated')
put('glb_wrong_magic.glb', b'gLTF' + valid[4:], 'error:neither GLB')
put('glb_version1.glb', glb(d, b, version=1), 'error:GLB version 1')
put('glb_length_lies.glb', glb(d, b, length_delta=1000), 'error:truncated')
put('glb_truncated_body.glb', valid[:len(valid) - 20], 'error:truncated')
put('glb_json_chunk_lies.glb', glb(d, b, json_len_delta=4096), 'error:JSON chunk declares')
put('glb_bin_chunk_lies.glb', glb(d, b, bin_len_delta=4096), 'error:GLB chunk declares')
put('glb_bad_json.glb', glb(None, b, raw_json=b'{"asset": {"version": "2.0"}, "meshes": [ oops'), 'error:JSON document is malformed')
put('glb_deep_json.glb', glb(None, b, raw_json=b'{"asset":{"version":"2.0"},"extras":' + b'[' * 100000 + b']' * 100000 + b'}'),
    'error:nested deeper')
# ---- accessors and views that lie
d, b = triangle_doc(count=1000000)
put('glb_accessor_count_lies.glb', glb(d, b), 'error:runs past its bufferView')
d, b = triangle_doc(count=4294967295)
put('glb_huge_count.glb', glb(d, b), 'error:(4294967295 elements) runs past its bufferView')
d, b = triangle_doc(view_len=100000)
put('glb_bufferview_outside.glb', glb(d, b), 'error:outside')
d, b = triangle_doc(index_value=7)
put('glb_index_out_of_range.glb', glb(d, b), 'error:out of range')
d, b = triangle_doc(stride=2)
put('glb_stride_bad.glb', glb(d, b), 'error:byteStride')
d, b = triangle_doc(extra=lambda doc: doc['accessors'][0].update(sparse={'count': 1, 'indices': {'bufferView': 1, 'componentType': 5123}, 'values': {'bufferView': 0}}))
put('glb_sparse.glb', glb(d, b), 'error:sparse')
d, b = triangle_doc(extra=lambda doc: doc['nodes'].__setitem__(0, {'mesh': 0, 'children': [0]}))
put('glb_node_cycle.glb', glb(d, b), 'error:cycle')
d, b = triangle_doc(extra=lambda doc: doc['scenes'][0].update(nodes=[5]))
put('glb_missing_node.glb', glb(d, b), 'error:node 5 does not exist')
d, b = triangle_doc(extra=lambda doc: doc['meshes'][0]['primitives'][0].update(attributes={'POSITION': 9}))
put('glb_missing_accessor.glb', glb(d, b), 'error:accessor 9 does not exist')
# the tinygltf 2.7 out-of-bounds image: a valid mesh plus an image from a lying bufferView
d, b = triangle_doc(extra=lambda doc: (doc['bufferViews'].append({'buffer': 0, 'byteOffset': 4000000, 'byteLength': 64}),
                                        doc.update(images=[{'bufferView': 2, 'mimeType': 'image/png'}])))
put('glb_image_bad_bufferview.glb', glb(d, b), 'decodes')
d, b = triangle_doc()
b2 = struct.pack('<9f', 0, 0, 0, float('nan'), 0, 0, 0, 1, 0) + b[36:]
put('glb_nan_positions.glb', glb(d, b2), 'report:nonfinite_vertices')
d, b = triangle_doc(extra=lambda doc: doc['buffers'][0].update(uri='../../etc/passwd'))
put('glb_external_uri.glb', glb(d, b), 'error:external URI refused')
# ---- Draco inside glTF
def draco_ext(view):
    def f(doc):
        doc['meshes'][0]['primitives'][0]['extensions'] = {'KHR_draco_mesh_compression': {'bufferView': view, 'attributes': {'POSITION': 0}}}
        doc['extensionsUsed'] = doc['extensionsRequired'] = ['KHR_draco_mesh_compression']
    return f
d, b = triangle_doc(extra=draco_ext(99))
put('glb_draco_bad_bufferview.glb', glb(d, b), 'error:bufferView does not exist')
d, b = triangle_doc(extra=draco_ext(0))
put('glb_draco_garbage.glb', glb(d, b), 'error:Draco')
d, b = triangle_doc(extra=lambda doc: (draco_ext(0)(doc), doc['meshes'][0]['primitives'][0]['extensions']['KHR_draco_mesh_compression'].update(bufferView='zero')))
put('glb_draco_bufferview_type.glb', glb(d, b), 'error:lacks bufferView')
# ---- .gltf files
doc = dict(triangle_doc()[0])
doc['buffers'] = [{'byteLength': 42, 'uri': '../outside.bin'}]
put('gltf_outside_folder.gltf', json.dumps(doc), "error:leaves the glTF's folder")
doc['buffers'] = [{'byteLength': 42, 'uri': '/etc/passwd'}]
put('gltf_absolute_uri.gltf', json.dumps(doc), "error:leaves the glTF's folder")
doc['buffers'] = [{'byteLength': 42, 'uri': 'data:application/octet-stream;base64,AAAA'}]
put('gltf_short_data_uri.gltf', json.dumps(doc), 'error:Failed to decode \'uri\'')
put('gltf_not_object.gltf', '[1, 2, 3]', 'error:nor glTF JSON')
# ---- PLY
put('ply_no_end_header.ply', 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n', 'error:no end_header')
put('ply_bad_format.ply', 'ply\nformat binary_middle_endian 1.0\nend_header\n', "error:unknown format")
put('ply_huge_count.ply', 'ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n' + '\0' * 24,
    'error:declares 4000000000 entries')
hdr = 'ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n'
put('ply_truncated_binary.ply', hdr.encode() + struct.pack('<30f', *range(30)), 'error:declares 100 entries')
hdr = 'ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n'
put('ply_list_count_lies.ply', hdr.encode() + struct.pack('<9f', *range(9)) + b'\xff' + struct.pack('<3i', 0, 1, 2), 'error:runs past the end')
put('ply_bad_index.ply', 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 99\n',
    'error:out of range')
put('ply_bad_number.ply', 'ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 zero 0\n', 'error:malformed')
# ---- OBJ
put('obj_index_out_of_range.obj', 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n', 'error:out of range')
put('obj_zero_index.obj', 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n', "error:bad face index")
put('obj_bad_vertex.obj', 'v 1 two 3\nf 1 1 1\n', 'error:malformed vertex')
put('obj_points_only.obj', 'v 0 0 0\nv 1 0 0\n', 'error:no faces')
put('obj_two_corner_face.obj', 'v 0 0 0\nv 1 0 0\nf 1 2\n', 'error:2 corners')
# ---- STL
put('stl_binary_count_lies.stl', b'\0' * 80 + struct.pack('<I', 1000000) + b'\0' * 50, 'error:declares 1000000 triangles')
put('stl_ascii_truncated.stl', 'solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n', 'error:truncated')
put('stl_ascii_bad_vertex.stl', 'solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 zero\n', 'error:malformed vertex')
# ---- OFF
put('off_counts_lie.off', 'OFF\n1000000 1000000 0\n0 0 0\n', 'error:declares 1000000 vertices')
put('off_bad_index.off', 'OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n', 'error:out of range')
put('off_truncated.off', 'OFF\n3 1 0\n0 0 0\n1 0 0\n', 'error:truncated')
# ---- raw Draco
def drc(name):
    with open(os.path.join(draco_dir, name), 'rb') as f:
        return f.read()
put('drc_header_only.drc', b'DRACO\x02\x02\x01\x01\x00\x00', 'error:Draco')
put('drc_truncated.drc', drc('bunny_gltf.drc')[:200], 'error:Draco')
put('drc_bad_version.drc', b'DRACO\x09\x09' + drc('test_nm.obj.edgebreaker.cl4.2.2.drc')[7:], 'error:Draco')
eb = bytearray(drc('test_nm.obj.edgebreaker.cl4.2.2.drc'))
for i in range(20, 60):
    eb[i] ^= 0xA5
put('drc_bitflip_connectivity.drc', bytes(eb), 'any')
rng = random.Random(1234)
put('drc_random_after_magic.drc', b'DRACO' + bytes(rng.randrange(256) for _ in range(56)), 'error:Draco')
# ---- no format at all
put('random_bytes.bin', bytes(rng.randrange(256) for _ in range(4096)), 'error:unrecognized')

with open(os.path.join(here, 'EXPECTED.tsv'), 'w') as f:
    f.write('# file\texpected (error:SUBSTRING of the message | decodes | report:PROBLEM | any = no crash)\n')
    for name, expect in rows:
        f.write(f'{name}\t{expect}\n')
print(len(rows), 'files')
