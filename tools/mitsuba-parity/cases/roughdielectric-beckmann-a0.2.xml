<!-- Rough dielectric, Beckmann (the default distribution) alpha 0.2, int_ior by name (water) -->
<bsdf version="3.0.0" type="roughdielectric">
    <float name="alpha" value="0.2"/>
    <string name="int_ior" value="water"/>
</bsdf>
