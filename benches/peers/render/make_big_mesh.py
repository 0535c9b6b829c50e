#!/usr/bin/env python3
"""Writes a scene with a mesh of about a million triangles, for timing luxel beside Mitsuba.

  python3 make_big_mesh.py OUT_DIR [--triangles N]

OUT_DIR gets big-mesh.ply (binary little-endian: a bumpy sphere of N triangles without
normals, which luxel and Mitsuba both smooth with computed vertex normals) and big-mesh.xml, a
Mitsuba 3 scene that luxel reads too: the mesh on a diffuse floor before a wall under a
rectangular light, path traced at max_depth 8.
Standard library only.
"""
import argparse
import math
import os
import struct

ap = argparse.ArgumentParser()
ap.add_argument("out")
ap.add_argument("--triangles", type=int, default=1_000_000)
a = ap.parse_args()
os.makedirs(a.out, exist_ok=True)

# A UV sphere of n_lat x n_lon quads (two triangles each, minus the pole fans' halves).
n_lon = int(math.sqrt(a.triangles))
n_lat = max(2, a.triangles // (2 * n_lon) + 1)
verts = [(0.0, 0.0, 1.0)]
for i in range(1, n_lat):
    th = math.pi * i / n_lat
    for j in range(n_lon):
        ph = 2 * math.pi * j / n_lon
        r = 1.0 + 0.04 * math.sin(9 * th) * math.sin(7 * ph)
        verts.append((r * math.sin(th) * math.cos(ph), r * math.sin(th) * math.sin(ph), r * math.cos(th)))
verts.append((0.0, 0.0, -1.0))
south = len(verts) - 1
faces = []


def ring(i, j):
    return 1 + (i - 1) * n_lon + (j % n_lon)


for j in range(n_lon):
    faces.append((0, ring(1, j), ring(1, j + 1)))
for i in range(1, n_lat - 1):
    for j in range(n_lon):
        a0, b0, c0, d0 = ring(i, j), ring(i + 1, j), ring(i + 1, j + 1), ring(i, j + 1)
        faces.append((a0, b0, c0))
        faces.append((a0, c0, d0))
for j in range(n_lon):
    faces.append((south, ring(n_lat - 1, j + 1), ring(n_lat - 1, j)))

with open(os.path.join(a.out, "big-mesh.ply"), "wb") as f:
    f.write(("ply\nformat binary_little_endian 1.0\nelement vertex %d\nproperty float x\n"
             "property float y\nproperty float z\nelement face %d\n"
             "property list uchar int vertex_indices\nend_header\n" % (len(verts), len(faces))).encode())
    f.write(b"".join(struct.pack("<3f", *v) for v in verts))
    f.write(b"".join(struct.pack("<B3i", 3, *t) for t in faces))

xml = """<scene version="3.0.0">
  <integrator type="path"><integer name="max_depth" value="8"/></integrator>
  <sensor type="perspective"><float name="fov" value="40"/>
    <transform name="to_world"><lookat origin="0, 1, 4.2" target="0, 0, 0" up="0, 1, 0"/></transform>
    <sampler type="independent"><integer name="sample_count" value="64"/></sampler>
    <film type="hdrfilm"><integer name="width" value="256"/><integer name="height" value="256"/><rfilter type="box"/></film>
  </sensor>
  <bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.8, 0.8, 0.8"/></bsdf>
  <bsdf type="diffuse" id="red"><rgb name="reflectance" value="0.7, 0.2, 0.15"/></bsdf>
  <shape type="ply"><string name="filename" value="big-mesh.ply"/><ref id="red"/>
    <transform name="to_world"><rotate x="1" angle="-90"/></transform></shape>
  <shape type="rectangle"><transform name="to_world"><scale value="4"/><rotate x="1" angle="-90"/><translate y="-1.05"/></transform><ref id="white"/></shape>
  <shape type="rectangle"><transform name="to_world"><scale value="4"/><translate z="-2"/></transform><ref id="white"/></shape>
  <shape type="rectangle"><transform name="to_world"><scale x="0.8" y="0.8"/><rotate x="1" angle="90"/><translate y="2.4"/></transform>
    <ref id="white"/><emitter type="area"><rgb name="radiance" value="12, 11, 10"/></emitter></shape>
</scene>
"""
open(os.path.join(a.out, "big-mesh.xml"), "w").write(xml)
print("%s: %d vertices, %d triangles" % (a.out, len(verts), len(faces)))
