<!-- An anisotropic rough copper sphere (GGX, alpha_u 0.05 along dp_du = the sphere's +u, alpha_v 0.4) under the sunny rustig_koppie sky: issue 14's anisotropy check. Mitsuba 3: mi.render(mi.load_file(this), spp=...); ours: skyport render this -o out.exr -->
<scene version="3.0.0">
    <default name="spp" value="256"/>
    <default name="distribution" value="ggx"/>
    <default name="alpha_u" value="0.05"/>
    <default name="alpha_v" value="0.4"/>
    <integrator type="path">
        <integer name="max_depth" value="8"/>
    </integrator>
    <sensor type="perspective">
        <float name="fov" value="32"/>
        <transform name="to_world">
            <lookat origin="3.2, 1.4, 2.6" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="128"/>
            <integer name="height" value="128"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <emitter type="envmap">
        <string name="filename" value="../../../../shared/scenes/env/rustig_koppie_puresky_1k.hdr"/>
    </emitter>
    <shape type="sphere">
        <bsdf type="roughconductor">
            <string name="material" value="Cu"/>
            <string name="distribution" value="$distribution"/>
            <float name="alpha_u" value="$alpha_u"/>
            <float name="alpha_v" value="$alpha_v"/>
        </bsdf>
    </shape>
</scene>
