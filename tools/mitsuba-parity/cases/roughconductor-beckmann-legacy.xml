<!-- Rough conductor in the 0.6 dialect: isotropic Beckmann alpha 0.25, silver. -->
<bsdf version="0.6.0" type="roughconductor">
    <string name="distribution" value="beckmann"/>
    <float name="alpha" value="0.25"/>
    <string name="material" value="Ag"/>
</bsdf>
