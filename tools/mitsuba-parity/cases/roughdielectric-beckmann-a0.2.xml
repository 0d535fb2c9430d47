<!-- Rough dielectric, Beckmann (the default distribution) alpha 0.2, int_ior by name (water)
     parity-tolerance: 7e-3 (Mitsuba's rational fit of Beckmann's masking, two factors of < 0.35%) -->
<bsdf version="3.0.0" type="roughdielectric">
    <float name="alpha" value="0.2"/>
    <string name="int_ior" value="water"/>
</bsdf>
