<!-- Rough dielectric in the 0.6 dialect: GGX alpha 0.25, intIOR by name (diamond), specularReflectance. -->
<bsdf version="0.6.0" type="roughdielectric">
    <string name="distribution" value="ggx"/>
    <float name="alpha" value="0.25"/>
    <string name="intIOR" value="diamond"/>
    <rgb name="specularReflectance" value="0.7, 0.7, 0.7"/>
</bsdf>
