<!-- Rough dielectric, GGX alpha 0.5, int_ior 1.33 / ext_ior 1.0, coloured transmittance and reflectance multipliers. -->
<bsdf version="3.0.0" type="roughdielectric">
    <string name="distribution" value="ggx"/>
    <float name="alpha" value="0.5"/>
    <float name="int_ior" value="1.33"/>
    <float name="ext_ior" value="1.0"/>
    <rgb name="specular_transmittance" value="0.9, 0.6, 0.3"/>
    <rgb name="specular_reflectance" value="0.5, 0.8, 1.0"/>
</bsdf>
