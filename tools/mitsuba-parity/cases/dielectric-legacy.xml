<!-- Smooth dielectric in the 0.6 dialect, named indices (water into air), tinted transmittance. -->
<bsdf version="0.6.0" type="dielectric">
    <string name="intIOR" value="water"/>
    <string name="extIOR" value="air"/>
    <rgb name="specularTransmittance" value="0.9, 0.95, 1.0"/>
</bsdf>
