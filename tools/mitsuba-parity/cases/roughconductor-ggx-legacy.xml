<!-- Rough conductor in the 0.6 dialect, GGX alpha 0.12, gold. -->
<bsdf version="0.6.0" type="roughconductor">
    <string name="distribution" value="ggx"/>
    <string name="material" value="Au"/>
    <float name="alpha" value="0.12"/>
</bsdf>
