<!-- Thin dielectric sheet, Mitsuba 3 names, index 1.7. -->
<bsdf version="3.0.0" type="thindielectric">
    <float name="int_ior" value="1.7"/>
</bsdf>
