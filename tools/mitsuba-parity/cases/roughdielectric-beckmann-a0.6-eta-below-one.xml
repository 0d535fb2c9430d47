<!-- Rough dielectric, Beckmann alpha 0.6, relative index below one (ext_ior 1.5 > int_ior 1.1): total internal reflection from the front.
     parity-tolerance: 7e-3 (Mitsuba's rational fit of Beckmann's masking, two factors of < 0.35%) -->
<bsdf version="3.0.0" type="roughdielectric">
    <string name="distribution" value="beckmann"/>
    <float name="alpha" value="0.6"/>
    <float name="int_ior" value="1.1"/>
    <float name="ext_ior" value="1.5"/>
</bsdf>
