<!-- Rough conductor, Beckmann alpha 0.4 (isotropic), silver: the pdf of Beckmann's visible-normal sampling (Mitsuba's default sample_visible).
     parity-tolerance: 7e-3 (Mitsuba's rational fit of Beckmann's masking, two factors of < 0.35%) -->
<bsdf version="3.0.0" type="roughconductor">
    <string name="material" value="Ag"/>
    <string name="distribution" value="beckmann"/>
    <float name="alpha" value="0.4"/>
</bsdf>
