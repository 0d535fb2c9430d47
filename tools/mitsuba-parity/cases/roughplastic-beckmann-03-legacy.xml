<!-- Rough plastic in the 0.6 dialect as the issue measured it (+2.2%): Beckmann alpha 0.3, linear.
     parity-tolerance: 7e-3 (Mitsuba's rational fit of Beckmann's masking, two factors of < 0.35%) -->
<bsdf version="0.6.0" type="roughplastic">
    <string name="distribution" value="beckmann"/>
    <float name="alpha" value="0.3"/>
    <rgb name="diffuseReflectance" value="0.6, 0.4, 0.2"/>
    <float name="intIOR" value="1.5"/>
</bsdf>
