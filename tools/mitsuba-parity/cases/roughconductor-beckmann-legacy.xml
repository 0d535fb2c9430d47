<!-- Rough conductor in the 0.6 dialect, Beckmann alpha 0.2 (the 0.6 default distribution), aluminium.
     parity-tolerance: 7e-3 (Mitsuba's rational fit of Beckmann's masking, two factors of < 0.35%) -->
<bsdf version="0.6.0" type="roughconductor">
    <string name="material" value="Al"/>
    <float name="alpha" value="0.2"/>
</bsdf>
