<!-- Rough dielectric in the 0.6 dialect: intIOR / extIOR, Beckmann alpha 0.3, specularTransmittance.
     parity-tolerance: 7e-3 (Mitsuba's rational fit of Beckmann's masking, two factors of < 0.35%) -->
<bsdf version="0.6.0" type="roughdielectric">
    <string name="distribution" value="beckmann"/>
    <float name="alpha" value="0.3"/>
    <float name="intIOR" value="1.7"/>
    <float name="extIOR" value="1.2"/>
    <rgb name="specularTransmittance" value="0.8, 0.8, 0.5"/>
</bsdf>
