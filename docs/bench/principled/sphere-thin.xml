<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="env" value="/work/shared/scenes/env/rustig_koppie_puresky_1k.hdr"/>
    <integrator type="path"><integer name="max_depth" value="16"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="30"/>
        <transform name="to_world"><lookat origin="0, 0.5, 4" target="0, 0, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="96"/><integer name="height" value="96"/><rfilter type="box"/></film>
    </sensor>
    <emitter type="envmap"><string name="filename" value="$env"/></emitter>
    <shape type="sphere"><bsdf type="principledthin"><rgb name="base_color" value="0.3, 0.6, 0.2"/><float name="roughness" value="0.5"/><float name="spec_trans" value="0.4"/><float name="diff_trans" value="1.0"/><float name="sheen" value="0.5"/><float name="eta" value="1.4"/></bsdf></shape>
</scene>
