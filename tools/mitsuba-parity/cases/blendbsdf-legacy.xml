<!-- blendbsdf in the 0.6 dialect: diffuse and a Beckmann rough conductor (aluminium), weight 0.5, the conductor's specularReflectance tinted.
     parity-tolerance: 7e-3 (Mitsuba's rational fit of Beckmann's masking, two factors of < 0.35%) -->
<bsdf version="0.6.0" type="blendbsdf">
    <float name="weight" value="0.5"/>
    <bsdf type="diffuse">
        <rgb name="reflectance" value="0.3, 0.6, 0.3"/>
    </bsdf>
    <bsdf type="roughconductor">
        <string name="distribution" value="beckmann"/>
        <float name="alpha" value="0.2"/>
        <string name="material" value="Al"/>
        <rgb name="specularReflectance" value="0.9, 0.8, 0.7"/>
    </bsdf>
</bsdf>
