<!-- Rough conductor, gold, anisotropic Beckmann: alpha_u 0.3, alpha_v 0.08 (the transposed kind of anisotropy).
     parity-tolerance: 7e-3 (Mitsuba's rational fit of Beckmann's masking, two factors of < 0.35%) -->
<bsdf version="3.0.0" type="roughconductor">
    <string name="material" value="Au"/>
    <string name="distribution" value="beckmann"/>
    <float name="alpha_u" value="0.3"/>
    <float name="alpha_v" value="0.08"/>
</bsdf>
