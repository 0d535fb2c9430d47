<!-- bumpmap over an anisotropic Beckmann conductor: the 4x4 height field (make_maps.py), its bilinear uv gradient scaled by 0.8 (steep: the bumped normal tilts far, flips and shadowing engage), on the table's unit parameterisation (dp_du = x, dp_dv = y).
     parity-tolerance: 7e-3 (Mitsuba's rational fit of Beckmann's masking, two factors of < 0.35%) -->
<bsdf version="3.0.0" type="bumpmap">
    <texture type="bitmap">
        <string name="filename" value="height-4x4.exr"/>
        <boolean name="raw" value="true"/>
    </texture>
    <float name="scale" value="0.8"/>
    <bsdf type="roughconductor">
        <string name="material" value="Au"/>
        <string name="distribution" value="beckmann"/>
        <float name="alpha_u" value="0.3"/>
        <float name="alpha_v" value="0.08"/>
    </bsdf>
</bsdf>
