<scene version="3.0.0">
    <!-- blendbsdf of a diffuse and a GGX 0.15 gold, weight 0.4, under the rustig_koppie sky -->
    <integrator type="path"/>
    <sensor type="perspective">
        <float name="fov" value="30"/>
        <transform name="to_world"><lookat origin="0, 0, 5" target="0, 0, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="64"/></sampler>
        <film type="hdrfilm"><integer name="width" value="64"/><integer name="height" value="64"/><rfilter type="box"/></film>
    </sensor>
    <emitter type="envmap"><string name="filename" value="../../../../shared/scenes/env/rustig_koppie_puresky_1k.hdr"/></emitter>
    <shape type="sphere">
        <bsdf type="blendbsdf"><float name="weight" value="0.4"/><bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.5, 0.2"/></bsdf><bsdf type="roughconductor"><string name="material" value="Au"/><string name="distribution" value="ggx"/><float name="alpha" value="0.15"/></bsdf></bsdf>
    </shape>
</scene>
