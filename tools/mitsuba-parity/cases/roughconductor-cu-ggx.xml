<!-- Rough conductor, copper, GGX alpha 0.3 (isotropic). -->
<bsdf version="3.0.0" type="roughconductor">
    <string name="material" value="Cu"/>
    <string name="distribution" value="ggx"/>
    <float name="alpha" value="0.3"/>
</bsdf>
