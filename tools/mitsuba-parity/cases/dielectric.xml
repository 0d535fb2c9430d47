<!-- Smooth dielectric (delta only), viewer outside and inside. -->
<bsdf version="3.0.0" type="dielectric">
    <float name="int_ior" value="1.5"/>
</bsdf>
