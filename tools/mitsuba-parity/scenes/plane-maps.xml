<!-- Two planes under the sunny rustig_koppie sky: left normalmap(roughconductor GGX 0.15 copper) with bumps-normal-64.exr, right bumpmap(diffuse) with bumps-height-64.exr (scale 0.02); both maps made by make_maps.py. The normal and bump map render check of issue 14. -->
<scene version="3.0.0">
    <default name="spp" value="256"/>
    <default name="bump_scale" value="0.02"/>
    <integrator type="path">
        <integer name="max_depth" value="8"/>
    </integrator>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, 3.2, 4.2" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="192"/>
            <integer name="height" value="128"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <emitter type="envmap">
        <string name="filename" value="../../../../shared/scenes/env/rustig_koppie_puresky_1k.hdr"/>
    </emitter>
    <shape type="rectangle">
        <transform name="to_world">
            <rotate x="1" angle="-90"/>
            <scale value="1.4"/>
            <translate x="-1.5"/>
        </transform>
        <bsdf type="normalmap">
            <texture name="normalmap" type="bitmap">
                <string name="filename" value="bumps-normal-64.exr"/>
                <boolean name="raw" value="true"/>
            </texture>
            <bsdf type="roughconductor">
                <string name="material" value="Cu"/>
                <string name="distribution" value="ggx"/>
                <float name="alpha" value="0.15"/>
            </bsdf>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <rotate x="1" angle="-90"/>
            <scale value="1.4"/>
            <translate x="1.5"/>
        </transform>
        <bsdf type="bumpmap">
            <texture type="bitmap">
                <string name="filename" value="bumps-height-64.exr"/>
                <boolean name="raw" value="true"/>
            </texture>
            <float name="scale" value="$bump_scale"/>
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.7, 0.6, 0.5"/>
            </bsdf>
        </bsdf>
    </shape>
</scene>
