<!-- Rough conductor, Beckmann alpha 0.4 (isotropic), silver: the pdf of Beckmann's visible-normal sampling (Mitsuba's default sample_visible). -->
<bsdf version="3.0.0" type="roughconductor">
    <string name="material" value="Ag"/>
    <string name="distribution" value="beckmann"/>
    <float name="alpha" value="0.4"/>
</bsdf>
