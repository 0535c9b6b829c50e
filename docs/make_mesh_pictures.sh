#!/usr/bin/env bash
# The README's before/after pictures of subdivision and simplification, rendered by luxel:
#   docs/make_mesh_pictures.sh        (LUXEL=target/release/luxel SPP=128)
# Subdivides Spot's control cage (Catmull-Clark, 3 levels) and simplifies the trefoil knot to
# 5 % of its faces with luxel itself, then renders each pair side by side (before on the left,
# after on the right; the coarse mesh of each pair flat-shaded, to show its faces) into
# docs/subdivide.png and docs/simplify.png.
set -euo pipefail
cd "$(dirname "$0")/.."
luxel="${LUXEL:-target/release/luxel}"
spp="${SPP:-128}"
[ -x "$luxel" ] || cargo build --release -q
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
cp scenes/meshes/spot-control-mesh.obj scenes/meshes/knot.obj "$tmp/"
"$luxel" mesh subdivide "$tmp/spot-control-mesh.obj" "$tmp/spot-cc3.obj" --scheme catmull-clark --levels 3 -q
"$luxel" mesh simplify "$tmp/knot.obj" "$tmp/knot-5.obj" --ratio 0.05 -q

# scene LEFT RIGHT ROTATE_Y SCALE Y COLOUR FLAT_LEFT FLAT_RIGHT: two meshes side by side on a
# floor, each shaded flat (its facets) or smooth.
scene() {
    cat <<TOML
[camera]
fov = 46
look_at = { eye = [0, 1.1, 5.2], target = [0, 0.15, 0] }

[film]
width = 640
height = 280

[integrator]
max_depth = 8

[sampler]
spp = $spp

[environment]
radiance = [0.55, 0.6, 0.68]

[materials.floor]
type = "diffuse"
reflectance = [0.6, 0.58, 0.55]

[materials.body]
type = "plastic"
diffuse_reflectance = $6

[[shapes]]
type = "rectangle"
material = "floor"
transform = [{ rotate = { axis = [1, 0, 0], angle = -90 } }, { scale = [12, 1, 12] }, { translate = [0, -0.62, 0] }]

[[shapes]]
type = "mesh"
file = "$1"
material = "body"
face_normals = $7
transform = [{ rotate = { axis = [0, 1, 0], angle = $3 } }, { scale = [$4, $4, $4] }, { translate = [-1.2, $5, 0] }]

[[shapes]]
type = "mesh"
file = "$2"
material = "body"
face_normals = $8
transform = [{ rotate = { axis = [0, 1, 0], angle = $3 } }, { scale = [$4, $4, $4] }, { translate = [1.2, $5, 0] }]
TOML
}
scene spot-control-mesh.obj spot-cc3.obj 90 0.8 -0.02 "[0.75, 0.72, 0.66]" true false > "$tmp/subdivide.toml"
scene knot.obj knot-5.obj 0 0.52 0.0 "[0.7, 0.08, 0.06]" false true > "$tmp/simplify.toml"
"$luxel" render "$tmp/subdivide.toml" -o docs/subdivide.png -q
"$luxel" render "$tmp/simplify.toml" -o docs/simplify.png -q
echo "wrote docs/subdivide.png and docs/simplify.png" >&2
