<scene version="3.0.0">
    <!-- GGX 0.2 rough glass (BK7) sphere under the rustig_koppie sky -->
    <integrator type="path"/>
    <sensor type="perspective">
        <float name="fov" value="30"/>
        <transform name="to_world"><lookat origin="0, 0, 5" target="0, 0, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="64"/></sampler>
        <film type="hdrfilm"><integer name="width" value="64"/><integer name="height" value="64"/><rfilter type="box"/></film>
    </sensor>
    <emitter type="envmap"><string name="filename" value="../../../../shared/scenes/env/rustig_koppie_puresky_1k.hdr"/></emitter>
    <shape type="sphere">
        <bsdf type="roughdielectric"><string name="distribution" value="ggx"/><float name="alpha" value="0.2"/></bsdf>
    </shape>
</scene>
