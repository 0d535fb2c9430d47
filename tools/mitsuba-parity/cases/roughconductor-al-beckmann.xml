<!-- Rough conductor, aluminium, isotropic Beckmann alpha 0.2 (the default distribution), sampled by visible normals (Mitsuba's default).
     parity-tolerance: 7e-3 (Mitsuba's rational fit of Beckmann's masking, two factors of < 0.35%) -->
<bsdf version="3.0.0" type="roughconductor">
    <string name="material" value="Al"/>
    <float name="alpha" value="0.2"/>
</bsdf>
