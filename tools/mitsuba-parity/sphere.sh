#!/usr/bin/env bash
# Renders a sphere with the BSDF of each named case (cases/NAME.xml) under an environment map
# with Mitsuba 3 and with skyport and prints the ratio of their means (the emitter is hidden,
# so the mean is over the sphere's pixels and whatever it reflects or transmits):
#   sphere.sh [--env FILE] [--spp N] [--size PX] NAME...
# Default env: ../shared/scenes/env/rustig_koppie_puresky_1k.hdr (a sunny sky).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
env="$root/../shared/scenes/env/rustig_koppie_puresky_1k.hdr"
spp=256
size=128
while [ $# -gt 0 ]; do
    case "$1" in
        --env) env="$(cd "$(dirname "$2")" && pwd)/$(basename "$2")"; shift 2 ;;
        --spp) spp="$2"; shift 2 ;;
        --size) size="$2"; shift 2 ;;
        *) break ;;
    esac
done
out="${OUT:-$root/target/mitsuba-parity/spheres}"
mkdir -p "$out"
for name in "$@"; do
    case_file="$here/cases/$name.xml"
    [ -f "$case_file" ] || { echo "no such case: $case_file" >&2; exit 1; }
    version="$(grep -o 'version="[^"]*"' "$case_file" | head -1)"
    # The case's <bsdf> without its version attribute (the scene carries it); comments dropped.
    bsdf="$(sed -e 's/<!--.*-->//' -e '/<!--/,/-->/d' -e "s/ $version//" "$case_file")"
    scene="$out/$name.xml"
    # Texture files the case names, beside the scene.
    find "$here/cases" -maxdepth 1 \( -name "*.png" -o -name "*.exr" \) -exec cp -f {} "$out/" \;
    cat > "$scene" <<XML
<scene $version>
    <integrator type="path">
        <integer name="max_depth" value="8"/>
        <boolean name="hide_emitters" value="true"/>
    </integrator>
    <sensor type="perspective">
        <float name="fov" value="28"/>
        <transform name="to_world"><lookat origin="0, 0.3, 4.5" target="0, 0, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="$size"/><integer name="height" value="$size"/><rfilter type="box"/></film>
    </sensor>
    <emitter type="envmap"><string name="filename" value="$env"/></emitter>
    <shape type="sphere">
$bsdf
    </shape>
</scene>
XML
    echo "== $name"
    OUT= "$here/render.sh" "$scene" "$spp" "$out/$name" --quiet | grep -E "mitsuba|mean|relMSE"
done
